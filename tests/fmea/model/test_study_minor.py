"""Small hostile-input fixes of a study's reading: a loss-of-function target of a study with
no redundant scheme was dropped without a word; a 30 000-character id made a 30 KB error line."""

from __future__ import annotations

import warnings

from conftest import run_cli

from fmea.errors import FmeaInputError, FmeaNote
from fmea.model.study import load_study


def test_a_loss_of_function_target_without_a_redundant_scheme_is_noted(study_copy):
    # the paper study with its passive vehicle and scheme A1 (no back-up) only; its targets keep
    # loss-of-function, which used to be dropped without a word
    blocks = (study_copy / "schemes.toml").read_text().split("\n[schemes.")
    keep = [blocks[0]] + [b for b in blocks[1:] if b.startswith(("passive]", "A1]"))]
    (study_copy / "schemes.toml").write_text("\n[schemes.".join(keep))
    (study_copy / "reference-results.toml").unlink()  # it names the other schemes
    (study_copy / "hazards.toml").unlink()  # it names the other schemes too
    with open(study_copy / "study.toml", "a") as fh:
        fh.write('\n[targets]\nloss-of-function = { sil = 1, source = "test" }\n')
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_study(study_copy)
    assert [str(w.message) for w in caught if issubclass(w.category, FmeaNote)] == [
        f"{study_copy / 'study.toml'}: targets.loss-of-function: not used: no scheme of the study is redundant, and "
        "loss of function is the hazard of a redundant scheme's channels"
    ]
    code, out, err = run_cli("occurrence", str(study_copy))
    assert code == 0 and "fmea: note: " + f"{study_copy / 'study.toml'}: targets.loss-of-function: not used" in err


def test_a_study_with_a_redundant_scheme_gives_no_such_note(study_copy):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_study(study_copy)
    assert not [w for w in caught if issubclass(w.category, FmeaNote)]


def test_a_long_quoted_value_is_cut_in_the_error_line():
    long_id = "x" * 30_000
    err = FmeaInputError(f"study/schemes.toml: schemes.{long_id}.layout", f"unknown layout {long_id!r} (known: a, b)")
    line = err.one_line()
    # 80 characters of a quoted value are kept, then "…" and the closing quote; an unbroken word
    # (the field path with the id) is cut at 80 characters the same way
    assert line == (f"study/schemes.toml: {('schemes.' + long_id)[:80]}…: unknown layout '{'x' * 80}…' (known: a, b)")
    assert str(err) != line  # the error itself keeps the whole value


def test_the_command_line_prints_a_short_line_for_a_huge_id(study_copy):
    long_id = "y" * 30_000
    with open(study_copy / "schemes.toml", "a") as fh:
        fh.write(f'\n[schemes.{long_id}]\nlayout = "no-such-layout"\nchannels = []\n')
    code, out, err = run_cli("occurrence", str(study_copy))
    assert code == 2 and len(err.splitlines()) == 1
    assert len(err) < 500


def test_a_loss_of_function_cause_without_a_redundant_scheme_is_noted(study_copy):
    """The same for a hazard of the hazard log whose cause is the loss of function."""
    blocks = (study_copy / "schemes.toml").read_text().split("\n[schemes.")
    keep = [blocks[0]] + [b for b in blocks[1:] if b.startswith(("passive]", "A1]"))]
    (study_copy / "schemes.toml").write_text("\n[schemes.".join(keep))
    (study_copy / "reference-results.toml").unlink()
    (study_copy / "hazards.toml").write_text(
        '[hazards.H03]\ntitle = "Loss of steering"\nseverity = "critical"\n'
        'causes = ["zero-force-all", "loss-of-function"]\n'
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        study = load_study(study_copy)
    assert [str(w.message) for w in caught if issubclass(w.category, FmeaNote)] == [
        f"{study_copy / 'hazards.toml'}: hazards.H03.causes[1]: not used: no scheme of the study is redundant, and "
        "loss of function is the hazard of a redundant scheme's channels"
    ]
    assert study.hazards["H03"].causes == ("zero-force-all", "loss-of-function")


def test_a_scheme_an_own_tree_leaves_out_is_noted(tmp_path):
    """The locomotive's curvature-vote tree models inverse-all in every declared scheme; a scheme
    added without it gets the generated tree, and a note says so."""
    import shutil

    from tests.conftest import ROOT

    folder = tmp_path / "loco"
    shutil.copytree(ROOT / "worksheets" / "locomotive", folder)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_study(folder)
    assert not [w for w in caught if "model_of" in str(w.message)]
    with open(folder / "schemes.toml", "a") as fh:
        fh.write('\n[schemes.LX]\nlayout = "all-axle-boxes"\nchannels = [{ role = "active", technology = "EMA" }]\n')
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_study(folder)
    notes = [str(w.message) for w in caught if issubclass(w.category, FmeaNote) and "model_of" in str(w.message)]
    assert len(notes) == 1
    assert "trees.curvature-vote.model_of" in notes[0] and "LX keeps the generated tree" in notes[0]
