"""Open-PSA Model Exchange Format (MEF) fault trees: read several files into one model, and
write valid MEF (:mod:`fmea.faulttree.mef_write`, re-exported here as :func:`write_mef` and
:func:`mef_text`) that reads back to the same model.

Reading is safe on hostile input (:mod:`fmea.faulttree.mef_xml`: defusedxml, nesting depth,
element count and file size limits). Every problem is one located error
(:class:`fmea.errors.FaultTreeError`, ``file:line``), never a traceback.

Supported: ``define-fault-tree`` (and ``define-component``, private names reached as
``component.name``), ``define-gate`` with and / or / atleast / not / xor / nand / nor (nested
formulas become anonymous gates ``<gate>#<n>``, numbered in document order; a bare
reference becomes a one-child OR), ``define-basic-event``, ``define-house-event``,
``define-parameter``, ``model-data``, ``define-CCF-group`` (beta-factor, MGL, alpha-factor),
references by ``gate``, ``basic-event``, ``house-event`` or plain ``event`` (type resolved by
name), labels and attributes, and the expressions of :mod:`fmea.faulttree.mef_expr`. Any
other element is a located error unless ``lenient=True``, which skips it and returns what
was ignored — except inside a gate formula or an expression, where skipping would change
the logic or the value, so those stay errors.

Names: an element whose ``<attribute name="id" value="..."/>`` maps onto its MEF name (see
:mod:`fmea.faulttree.mef_names`) gets that original id back, so a file the toolkit wrote
reads back with the toolkit's ids; a CCF group carries its members' ids as
``id-of-<member>`` attributes. A basic event defined by an expression keeps it
(``mef_expression``) with the parameters it uses (``mef_parameters``: ``(name, expression)``
pairs), so that it is written back as it was.

Gates are global across files; each gate that is no other gate's child is a top event,
giving one :class:`FaultTree` per top in :class:`MefModel`, named after its
``define-fault-tree`` when that defines one top only (else after the top). With several
tops each tree holds only what its top reaches; at most :data:`MAX_SPLIT_NODES` nodes in
all the trees together.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmea.errors import FaultTreeError
from fmea.faulttree import mef_expr
from fmea.faulttree.digraph import descendants
from fmea.faulttree.mef_names import ORIGINAL_ID_ATTRIBUTE, original_id
from fmea.faulttree.mef_xml import MAX_DEPTH, MAX_ELEMENTS, MAX_FILE_BYTES, parse_xml
from fmea.faulttree.model import CCF_MODELS, GATE_TYPES, FaultTree, MefModel, find_cycle
from fmea.faulttree.records import Record

if TYPE_CHECKING:  # imported on first use (module __getattr__ below)
    from fmea.faulttree.mef_write import mef_text, write_mef

__all__ = [
    "DEFAULT_MISSION_TIME_H",
    "MAX_DEPTH",
    "MAX_ELEMENTS",
    "MAX_FILE_BYTES",
    "MAX_SPLIT_NODES",
    "MefModel",
    "mef_text",
    "read_mef",
    "write_mef",
]

DEFAULT_MISSION_TIME_H = 8760.0
#: most nodes in all the trees of a model with several top events, together
MAX_SPLIT_NODES = 5_000_000
FORMULA_TAGS = frozenset(GATE_TYPES)
REF_TAGS = {"event": None, "gate": "gate", "basic-event": "basic", "house-event": "house"}
MEMBER_ID_PREFIX = "id-of-"
#: MEF attribute names that are fields of the tree's nodes: kept as ``"@" + name``
RESERVED_ATTRIBUTES = frozenset(
    {
        "kind",
        "probability",
        "label",
        "location",
        "state",
        "type",
        "children",
        "k",
        "event_id",
        "gate_id",
        "group_id",
        "members",
        "model",
        "factors",
        "mef_expression",
        "mef_parameters",
        "ccf_member_of",
    }
)


class _Def(Record):
    """One definition read: its ``kind`` (gate, basic, house, parameter), full MEF ``name``,
    element, location, scope, label, attributes, ``orig`` (the id the toolkit uses) and
    ``tree`` (the MEF name of the define-fault-tree it is in)."""

    _fields = ("kind", "name", "elem", "where", "scope", "label", "attrs", "orig", "tree")

    def __init__(
        self,
        kind: str,
        name: str,
        elem: Any,
        where: str,
        scope: tuple[str, ...],
        label: str = "",
        attrs: dict[str, Any] | None = None,
        orig: str = "",
        tree: str | None = None,
    ) -> None:
        self.kind = kind
        self.name = name
        self.elem = elem
        self.where = where
        self.scope = scope
        self.label = label
        self.attrs: dict[str, Any] = {} if attrs is None else attrs
        self.orig = orig
        self.tree = tree


def _typed(value: str, type_: str | None, where: str, name: str) -> Any:
    """An attribute's value by its type; a located error for a value of the wrong type."""
    if type_ in ("int", "float", "bool"):
        try:
            canonical = mef_expr.canonical_value(type_, value)
        except mef_expr.ExprError:
            want = {"int": "an integer", "float": "a number", "bool": "true or false"}[type_]
            raise FaultTreeError(where, f"attribute {name!r} of type {type_} needs {want}, got {value!r}") from None
        if type_ == "int":
            return int(canonical)
        if type_ == "float":
            return float(canonical.replace("INF", "inf"))
        return canonical == "true"
    return value


class _Reader:
    def __init__(self, lenient: bool, mission_time_h: float) -> None:
        self.lenient = lenient
        self.mission_time_h = mission_time_h
        self.ignored: list[str] = []
        self.defs: dict[str, _Def] = {}  # full MEF name -> definition
        self.ccf: list[tuple[Any, str, tuple[str, ...]]] = []
        self.ccf_members: dict[str, str] = {}  # member MEF name -> where
        self.node_ids: dict[str, str] = {}  # full MEF name -> toolkit id
        self.tree_names: list[str] = []  # define-fault-tree MEF names, in order
        self.tree_orig: dict[str, str] = {}  # define-fault-tree MEF name -> original name
        self.current_tree: str | None = None
        self.file = ""
        self._param_values: dict[str, float] = {}
        self._param_exprs: dict[str, tuple] = {}

    # -- helpers
    def where(self, elem) -> str:
        return f"{self.file}:{getattr(elem, 'line', 0)}"

    def unknown(self, elem, context: str) -> None:
        msg = f"<{elem.tag}> is not supported in {context}"
        if not self.lenient:
            raise FaultTreeError(self.where(elem), msg + " (use --lenient to ignore it)")
        self.ignored.append(f"{self.where(elem)}: {msg}")

    def name_of(self, elem) -> str:
        name = (elem.get("name") or "").strip()
        if not name:
            raise FaultTreeError(self.where(elem), f"<{elem.tag}> needs a name attribute")
        return name

    def label_attrs(self, elem) -> tuple[str, dict[str, Any]]:
        label = ""
        attrs: dict[str, Any] = {}
        for child in elem:
            if child.tag == "label":
                label = " ".join((child.text or "").split())
            elif child.tag == "attributes":
                for a in child:
                    if a.tag != "attribute":
                        self.unknown(a, "<attributes>")
                        continue
                    key = self.name_of(a)
                    value = _typed(a.get("value", ""), a.get("type"), self.where(a), key)
                    attrs[f"@{key}" if key in RESERVED_ATTRIBUTES else key] = value
        return label, attrs

    def id_of(self, full: str) -> str:
        return self.node_ids.get(full, full)

    # -- pass 1: collect definitions
    def collect(self, root, path: Path) -> None:
        self.file = str(path)
        if root.tag != "opsa-mef":
            raise FaultTreeError(self.where(root), f"the root element must be <opsa-mef>, got <{root.tag}>")
        for elem in root:
            tag = elem.tag
            if tag == "define-fault-tree":
                name = self.name_of(elem)
                if name in self.tree_orig:
                    raise FaultTreeError(self.where(elem), f"fault tree {name!r} is defined twice")
                _, attrs = self.label_attrs(elem)
                self.tree_names.append(name)
                self.tree_orig[name] = original_id(name, attrs.get(ORIGINAL_ID_ATTRIBUTE)) or name
                self.current_tree = name
                self.container(elem, ())
                self.current_tree = None
            elif tag == "model-data":
                self.container(elem, (), model_data=True)
            elif tag in (
                "define-basic-event",
                "define-house-event",
                "define-parameter",
                "define-gate",
                "define-CCF-group",
            ):
                self.definition(elem, ())
            elif tag in ("label", "attributes"):
                continue
            else:
                self.unknown(elem, "<opsa-mef>")

    def container(self, elem, scope: tuple, model_data: bool = False) -> None:
        for child in elem:
            if child.tag in ("label", "attributes"):
                continue
            if child.tag == "define-component" and not model_data:
                name = self.name_of(child)
                private = child.get("role", "public") == "private"
                self.container(child, scope + ((name, private),))
            elif child.tag in ("define-gate", "define-CCF-group") and model_data:
                self.unknown(child, "<model-data>")
            elif child.tag in (
                "define-basic-event",
                "define-house-event",
                "define-parameter",
                "define-gate",
                "define-CCF-group",
            ):
                self.definition(child, scope)
            else:
                self.unknown(child, f"<{elem.tag}>")

    def register(self, kind: str, name: str, elem, scope) -> None:
        where = self.where(elem)
        private_path = [n for n, priv in scope if priv]
        full = ".".join([*(n for n, _ in scope if _), name]) if private_path else name
        if full in self.defs:
            raise FaultTreeError(where, f"{name!r} is defined twice (first at {self.defs[full].where})")
        label, attrs = self.label_attrs(elem)
        orig = original_id(name, attrs.get(ORIGINAL_ID_ATTRIBUTE)) if full == name else None
        if orig is not None:
            del attrs[ORIGINAL_ID_ATTRIBUTE]
        elif attrs.get(ORIGINAL_ID_ATTRIBUTE) == full:
            del attrs[ORIGINAL_ID_ATTRIBUTE]  # an id equal to the name says nothing
        self.defs[full] = _Def(
            kind,
            full,
            elem,
            where,
            tuple(n for n, priv in scope if priv),
            label,
            attrs,
            orig or full,
            self.current_tree,
        )
        if kind != "parameter":
            self.node_ids[full] = orig or full

    def definition(self, elem, scope) -> None:
        tag = elem.tag
        name = self.name_of(elem)
        if tag == "define-gate":
            self.register("gate", name, elem, scope)
        elif tag == "define-basic-event":
            self.register("basic", name, elem, scope)
        elif tag == "define-house-event":
            self.register("house", name, elem, scope)
        elif tag == "define-parameter":
            self.register("parameter", name, elem, scope)
        else:
            self.ccf.append((elem, self.file, tuple(n for n, priv in scope if priv)))

    # -- resolution
    def resolve(self, name: str, scope: tuple[str, ...], want: str | None, elem, file: str) -> str:
        """The toolkit id of a reference."""
        for i in range(len(scope), -1, -1):
            full = ".".join([*scope[:i], name])
            d = self.defs.get(full)
            if d is not None and d.kind != "parameter" and (want is None or d.kind == want):
                return self.id_of(full)
            if full in self.ccf_members and want in (None, "basic"):
                return self.id_of(full)
        found = self.defs.get(name)
        where = f"{file}:{getattr(elem, 'line', 0)}"
        if found is not None and want is not None and found.kind != want:
            raise FaultTreeError(where, f"{name!r} is a {found.kind}, referenced here as <{elem.tag}>")
        raise FaultTreeError(where, f"undefined {'event' if want in (None, 'basic', 'house') else want} {name!r}")

    # -- expressions
    def expression(self, elem, file: str) -> tuple:
        """An expression element as a tuple; located errors for unknown tags, wrong arity
        and constants whose value the schema refuses (``<int value="1.5"/>``)."""
        tag = elem.tag
        where = f"{file}:{elem.line}"
        if tag not in mef_expr.ARITY:
            raise FaultTreeError(where, f"unsupported expression <{tag}>")
        args = tuple(self.expression(c, file) for c in elem if c.tag not in ("label", "attributes"))
        problem = mef_expr.check_arity(tag, len(args))
        if problem:
            raise FaultTreeError(where, problem)
        if tag in ("float", "int", "bool", "constant"):
            try:
                attrs: tuple = (("value", mef_expr.canonical_value(tag, elem.get("value"))),)
            except mef_expr.ExprError as exc:
                raise FaultTreeError(where, str(exc)) from None
        elif tag == "parameter":
            attrs = (("name", (elem.get("name") or "").strip()),)
        else:
            attrs = ()
        return (tag, attrs, *args)

    def value_of(self, expr: tuple, where: str) -> float:
        try:
            return mef_expr.evaluate(expr, self.parameter_value, self.mission_time_h)
        except mef_expr.ExprError as exc:
            raise FaultTreeError(where, str(exc)) from None
        except (OverflowError, ZeroDivisionError, ValueError) as exc:
            raise FaultTreeError(where, f"the expression cannot be evaluated: {exc}") from None

    def parameter_expr(self, name: str) -> tuple:
        expr = self._param_exprs.get(name)
        if expr is None:
            d = self.defs.get(name)
            if d is None or d.kind != "parameter":
                raise mef_expr.ExprError(f"undefined parameter {name!r}")
            expr = self._param_exprs[name] = self.single_expression(d)
        return expr

    def parameter_value(self, name: str) -> float:
        """A parameter's value; the parameters it uses are evaluated first, without
        recursion, so a long chain of parameters cannot exhaust the stack."""
        if name in self._param_values:
            return self._param_values[name]
        stack: list[tuple[str, bool]] = [(name, False)]
        path: list[str] = []
        on_path: set[str] = set()
        while stack:
            n, expanded = stack.pop()
            if expanded:
                d = self.defs[n]
                self._param_values[n] = self.value_of(self.parameter_expr(n), d.where)
                path.pop()
                on_path.discard(n)
                continue
            if n in self._param_values:
                continue
            if n in on_path:
                raise mef_expr.ExprError(
                    "parameters refer to each other in a cycle: " + " -> ".join([*path[path.index(n) :], n])
                )
            expr = self.parameter_expr(n)
            path.append(n)
            on_path.add(n)
            stack.append((n, True))
            stack.extend((dep, False) for dep in mef_expr.parameter_names(expr) if dep not in self._param_values)
        return self._param_values[name]

    def parameters_used(self, expr: tuple) -> tuple:
        """``(original name, expression)`` of every parameter ``expr`` needs, by name."""
        out: dict[str, tuple] = {}
        stack = list(mef_expr.parameter_names(expr))
        while stack:
            n = stack.pop()
            if n in out:
                continue
            e = self.parameter_expr(n)
            out[n] = e
            stack.extend(mef_expr.parameter_names(e))
        rename = self.parameter_id
        return tuple(sorted((rename(n), mef_expr.rename_parameters(e, rename)) for n, e in out.items()))

    def parameter_id(self, name: str) -> str:
        d = self.defs.get(name)
        return d.orig if d is not None else name

    def stored_expression(self, expr: tuple, attrs: dict[str, Any]) -> None:
        """Keep a non-constant expression (and its parameters) on the node for writing back."""
        if expr[0] != "float":
            attrs["mef_expression"] = mef_expr.rename_parameters(expr, self.parameter_id)
            params = self.parameters_used(expr)
            if params:
                attrs["mef_parameters"] = params

    def single_expression(self, d: _Def) -> tuple:
        exprs = [c for c in d.elem if c.tag not in ("label", "attributes")]
        file = d.where.rsplit(":", 1)[0]
        if len(exprs) != 1:
            raise FaultTreeError(d.where, f"{d.name!r} needs exactly one expression, got {len(exprs)}")
        return self.expression(exprs[0], file)

    # -- pass 2: build
    def build(self, model_name: str) -> MefModel:
        ft = FaultTree(model_name)
        # CCF members are basic events defined by their group
        groups = []
        for elem, file, scope in self.ccf:
            groups.append(self.ccf_group(elem, file, scope))
        for d in self.defs.values():
            if d.kind == "basic":
                if d.name in self.ccf_members:
                    raise FaultTreeError(d.where, f"{d.name!r} is a CCF group member and must not be defined again")
                exprs = [c for c in d.elem if c.tag not in ("label", "attributes")]
                if not exprs:
                    raise FaultTreeError(d.where, f"basic event {d.name!r} has no probability expression")
                expr = self.single_expression(d)
                p = self.value_of(expr, d.where)
                if not (0.0 <= p <= 1.0) or math.isnan(p):
                    raise FaultTreeError(d.where, f"basic event {d.name!r}: probability must be in [0, 1], got {p!r}")
                attrs = dict(d.attrs)
                rate = attrs.pop("rate_per_h", None)
                if rate is None:
                    rate = self.rate(expr, d.where)
                self.stored_expression(expr, attrs)
                ft.add_basic_event(d.orig, p, rate_per_h=rate, label=d.label, location=d.where, **attrs)
            elif d.kind == "house":
                exprs = [c for c in d.elem if c.tag not in ("label", "attributes")]
                state = False  # MEF default for a house event without a constant
                if exprs:
                    if len(exprs) != 1 or exprs[0].tag not in ("constant", "bool"):
                        raise FaultTreeError(
                            d.where, f'house event {d.name!r} takes one <constant value="true|false"/>'
                        )
                    state = self.value_of(self.expression(exprs[0], d.where.rsplit(":", 1)[0]), d.where) == 1.0
                ft.add_house_event(d.orig, state, label=d.label, location=d.where, **d.attrs)
        for g in groups:
            for m in g["members"]:
                ft.add_basic_event(
                    self.id_of(m), g["q"], rate_per_h=g["rate"], location=g["where"], **{"ccf_member_of": g["id"]}
                )
        for d in list(self.defs.values()):
            if d.kind == "gate":
                self.gate(ft, d)
        for g in groups:
            ft.add_ccf_group(
                g["id"],
                [self.id_of(m) for m in g["members"]],
                g["model"],
                g["factors"],
                probability=g["q"],
                rate_per_h=g["rate"],
                label=g["label"],
                location=g["where"],
                **g["attrs"],
            )
        return self.split(ft, model_name)

    def rate(self, expr: tuple, where: str) -> float | None:
        try:
            return mef_expr.rate_of(expr, self.parameter_value, self.mission_time_h)
        except mef_expr.ExprError as exc:
            raise FaultTreeError(where, str(exc)) from None

    def ccf_group(self, elem, file: str, scope) -> dict[str, Any]:
        self.file = file
        where = self.where(elem)
        name = self.name_of(elem)
        model = elem.get("model", "")
        if model not in CCF_MODELS:
            raise FaultTreeError(
                where, f"CCF group {name!r}: model must be one of {', '.join(CCF_MODELS)}, got {model!r}"
            )
        members: list[str] = []
        dist = None
        factor_elems = []
        label, attrs = self.label_attrs(elem)
        for child in elem:
            if child.tag == "members":
                for m in child:
                    if m.tag not in ("basic-event", "event"):
                        self.unknown(m, "<members>")
                        continue
                    members.append(".".join([*scope, self.name_of(m)]))
            elif child.tag == "distribution":
                exprs = list(child)
                if len(exprs) != 1:
                    raise FaultTreeError(self.where(child), "<distribution> takes one expression")
                dist = self.expression(exprs[0], file)
            elif child.tag == "factor":
                factor_elems.append(child)
            elif child.tag == "factors":
                for f in child:
                    if f.tag == "factor":
                        factor_elems.append(f)
                    else:
                        self.unknown(f, "<factors>")
            elif child.tag not in ("label", "attributes"):
                self.unknown(child, "<define-CCF-group>")
        if len(members) < 2:
            raise FaultTreeError(where, f"CCF group {name!r} needs at least two members, got {len(members)}")
        if len(set(members)) != len(members):
            raise FaultTreeError(where, f"CCF group {name!r} lists a member twice")
        if dist is None:
            raise FaultTreeError(where, f"CCF group {name!r} needs a <distribution>")
        gid = (original_id(name, attrs.get(ORIGINAL_ID_ATTRIBUTE)) if not scope else None) or name
        if gid != name or attrs.get(ORIGINAL_ID_ATTRIBUTE) == name:
            del attrs[ORIGINAL_ID_ATTRIBUTE]
        for m in members:
            if m in self.ccf_members:
                raise FaultTreeError(where, f"{m!r} is a member of two CCF groups (also at {self.ccf_members[m]})")
            self.ccf_members[m] = where
            key = MEMBER_ID_PREFIX + m
            orig = original_id(m, attrs.get(key)) if "." not in m else None
            if orig is not None:
                del attrs[key]
            self.node_ids[m] = orig or m
        q = self.value_of(dist, where)
        if not (0.0 <= q <= 1.0):
            raise FaultTreeError(where, f"CCF group {name!r}: probability must be in [0, 1], got {q!r}")
        rate = attrs.pop("rate_per_h", None)
        if rate is None:
            rate = self.rate(dist, where)
        self.stored_expression(dist, attrs)
        factors = self.factors(name, model, len(members), factor_elems, file)
        return {
            "id": gid,
            "q": q,
            "rate": rate,
            "model": model,
            "factors": factors,
            "members": members,
            "where": where,
            "label": label,
            "attrs": attrs,
        }

    def factors(self, name, model, m, elems, file) -> list[float]:
        first = {"beta-factor": m, "MGL": 2, "alpha-factor": 1}[model]
        levelled: dict[int, float] = {}
        nxt = first
        for f in elems:
            fw = f"{file}:{f.line}"
            raw = f.get("level")
            if raw is None:
                level = nxt
            else:
                try:
                    level = int(mef_expr.canonical_value("int", raw))
                except mef_expr.ExprError:
                    level = 0
                if level < 1:
                    raise FaultTreeError(
                        fw, f"CCF group {name!r}: factor level must be a positive integer, got {raw!r}"
                    )
            exprs = [c for c in f if c.tag not in ("label", "attributes")]
            if len(exprs) != 1:
                raise FaultTreeError(fw, "<factor> takes one expression")
            if level in levelled:
                raise FaultTreeError(fw, f"CCF group {name!r}: factor level {level} given twice")
            levelled[level] = self.value_of(self.expression(exprs[0], file), fw)
            nxt = level + 1
        want = {"beta-factor": [m], "MGL": list(range(2, m + 1)), "alpha-factor": list(range(1, m + 1))}[model]
        if model == "beta-factor" and len(levelled) == 1:
            return list(levelled.values())
        if sorted(levelled) != want:
            raise FaultTreeError(
                f"{file}:{elems[0].line}" if elems else f"{file}",
                f"CCF group {name!r} ({model}, {m} members) needs factors for levels {want}, got {sorted(levelled)}",
            )
        return [levelled[k] for k in want]

    def gate(self, ft: FaultTree, d: _Def) -> None:
        """One ``define-gate`` and its nested formulas (anonymous gates ``id#n``). Nesting is
        bounded by :data:`MAX_DEPTH`, and walked with an explicit stack."""
        file = d.where.rsplit(":", 1)[0]
        formulas = [c for c in d.elem if c.tag not in ("label", "attributes")]
        if len(formulas) != 1:
            raise FaultTreeError(d.where, f"gate {d.name!r} needs exactly one formula, got {len(formulas)}")
        # anonymous gates are numbered in document order (pre-order), found without recursion
        ids = {id(formulas[0]): d.orig}
        order = [formulas[0]]
        stack = [formulas[0]]
        while stack:
            elem = stack.pop()
            nested = [c for c in elem if c.tag not in ("label", "attributes", "constant") and c.tag not in REF_TAGS]
            if elem is not formulas[0] or elem.tag in FORMULA_TAGS:
                stack.extend(reversed(nested))
            if elem is not formulas[0]:
                ids[id(elem)] = f"{d.orig}#{len(order)}"
                order.append(elem)
        for elem in order:
            gid = ids[id(elem)]
            label, attrs = (d.label, d.attrs) if elem is formulas[0] else ("", {})
            where = f"{file}:{elem.line}"
            tag = elem.tag
            if tag in REF_TAGS or tag == "constant":
                ft.add_gate(gid, "or", [self.child(ft, elem, d, file)], label=label, location=where, **attrs)
                continue
            if tag not in FORMULA_TAGS:
                raise FaultTreeError(where, f"unsupported formula <{tag}> in gate {d.name!r}")
            kids: list[str] = []
            seen: set[str] = set()
            for c in elem:
                if c.tag in ("label", "attributes"):
                    continue
                kid = ids[id(c)] if id(c) in ids else self.child(ft, c, d, file)
                if kid in seen:
                    if tag in ("and", "or", "nand", "nor"):
                        continue  # x AND x = x
                    raise FaultTreeError(f"{file}:{c.line}", f"{kid!r} appears twice under <{tag}>")
                seen.add(kid)
                kids.append(kid)
            k = None
            if tag == "atleast":
                try:
                    k = int(mef_expr.canonical_value("int", elem.get("min")))
                except mef_expr.ExprError:
                    raise FaultTreeError(
                        where, f"<atleast> needs an integer min attribute, got {elem.get('min')!r}"
                    ) from None
            ft.add_gate(gid, tag, kids, label=label, k=k, location=where, **attrs)

    def child(self, ft, c, d: _Def, file) -> str:
        if c.tag in REF_TAGS:
            return self.resolve(self.name_of(c), d.scope, REF_TAGS[c.tag], c, file)
        state = str(c.get("value", "")).strip().lower()
        if state in ("1", "0"):
            state = "true" if state == "1" else "false"
        if state not in ("true", "false"):
            raise FaultTreeError(f"{file}:{c.line}", '<constant> needs value="true" or "false"')
        hid = f"__constant_{state}__"
        if ft.kind(hid) is None:
            ft.add_house_event(hid, state == "true", label=f"constant {state}")
        return hid

    def split(self, ft: FaultTree, model_name: str) -> MefModel:
        ft_validate_structure(ft)
        g = ft._g
        tops = [n for n in ft.gates if g.in_degree(n) == 0]
        model = MefModel(model_name)
        if not tops:
            if ft.gates:  # every gate has a parent: a cycle
                ft.top = ft.gates[0]
                ft.validate()
            raise FaultTreeError(model_name, "the model defines no gate (no top event)")
        container = {d.orig: d.tree for d in self.defs.values() if d.kind == "gate"}
        per_tree: dict[str | None, int] = {}
        for t in tops:
            per_tree[container.get(t)] = per_tree.get(container.get(t), 0) + 1

        def name_of(top: str) -> str:
            tree = container.get(top)
            if tree is not None and per_tree[tree] == 1:
                return self.tree_orig[tree]
            if len(tops) == 1 and len(self.tree_names) == 1:
                return self.tree_orig[self.tree_names[0]]
            return top

        if len(tops) == 1:
            ft.top = tops[0]
            if container.get(tops[0]) is not None or len(self.tree_names) == 1:
                ft.name = name_of(tops[0])
            ft.validate()
            model.trees.append(ft)
            return model
        total = 0
        position = {n: i for i, n in enumerate(g.nodes)}
        for top in tops:
            reach = {top} | descendants(g, top)
            total += len(reach)
            if total > MAX_SPLIT_NODES:
                raise FaultTreeError(
                    model_name,
                    f"the model's {len(tops)} top events reach more than {MAX_SPLIT_NODES} nodes in all; refused",
                )
            tree = _subtree(ft, reach, name_of(top), position)
            tree.top = top
            tree.validate()
            model.trees.append(tree)
        return model


_ATOMS = (str, int, float, bool, type(None))


def _copy_attrs(data: dict) -> dict:
    """A deep copy of a node's attributes, quick for the usual ones (atoms and lists of
    atoms, such as a gate's children); anything else goes through ``copy.deepcopy``."""
    out: dict[str, Any] = {}
    for key, v in data.items():
        if isinstance(v, _ATOMS):
            out[key] = v
        elif type(v) is list and all(isinstance(x, _ATOMS) for x in v):
            out[key] = list(v)
        else:
            out[key] = copy.deepcopy(v)
    return out


def _subtree(ft: FaultTree, reach: set[str], name: str, position: dict[str, int]) -> FaultTree:
    """An independent tree of the nodes in ``reach`` (and the CCF groups touching them),
    in the model's node order (``position[n]``: sorting the kept nodes, not scanning the
    whole model per top event, which was quadratic for 10 000 tops)."""
    groups = {gid: grp for gid, grp in ft.ccf_groups.items() if any(m in reach for m in grp.members)}
    keep = reach | {m for grp in groups.values() for m in grp.members}
    tree = FaultTree(name)
    g = ft._g  # read only
    sub = tree._edit()
    for n in sorted(keep, key=position.__getitem__):
        sub.add_node(n, **_copy_attrs(g.nodes[n]))
    for n in sub.nodes:
        for c in g.successors(n):
            sub.add_edge(n, c)
    tree.ccf_groups = copy.deepcopy(groups)
    return tree


def ft_validate_structure(ft: FaultTree) -> None:
    """Undefined children and cycles, checked before the top is known."""
    g = ft._g
    for n, data in g.nodes(data=True):
        if data.get("kind") is None:
            parent = sorted(g.predecessors(n))[0]
            raise FaultTreeError(ft._where(parent), f"undefined event {n!r} (child of {parent!r})")
    cycle = find_cycle(g)
    if cycle:
        raise FaultTreeError(ft._where(cycle[0]), f"the gates form a cycle: {' -> '.join(cycle)}")


def read_mef(
    paths: str | os.PathLike | Sequence[str | os.PathLike],
    lenient: bool = False,
    mission_time_h: float = DEFAULT_MISSION_TIME_H,
) -> tuple[MefModel, list[str]]:
    """Read one or more MEF files as one model.

    Returns the model (one :class:`FaultTree` per top event) and the list of what was
    ignored (``file:line: what``; empty unless ``lenient``). ``mission_time_h`` (hours)
    is the value of ``<system-mission-time/>``. Raises :class:`FaultTreeError` with a
    ``file:line`` location for anything the user must fix.
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [Path(p) for p in paths]
    if not paths:
        raise FaultTreeError("", "no MEF file given")
    reader = _Reader(lenient, mission_time_h)
    for path in paths:
        root = parse_xml(path)
        reader.collect(root, path)
    name = paths[0].stem
    model = reader.build(name)
    return model, reader.ignored


def __getattr__(name: str) -> Any:
    """:func:`write_mef` and :func:`mef_text` of :mod:`fmea.faulttree.mef_write`, imported on
    first use: reading a model never needs the writer (its import is a tenth of ``fmea fta``)."""
    if name in ("write_mef", "mef_text"):
        from fmea.faulttree import mef_write

        return getattr(mef_write, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
