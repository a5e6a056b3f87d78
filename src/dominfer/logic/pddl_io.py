"""PDDL text for domains and problems, written and parsed through the ``pddl`` library.

The supported fragment is what dominfer learns and Fast Downward accepts: STRIPS with typing and
negative preconditions (conjunctions of literals as preconditions, conjunctions of literals as
effects, conjunctive goals). Anything else is refused with a :class:`PDDLError` naming the file.
PDDL is case-insensitive; names are read in lower case.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from dominfer.atomic import atomic_write_text
from dominfer.errors import DominferError, LogicError, PDDLError
from dominfer.logic.action import Action
from dominfer.logic.action_names import check_not_reserved
from dominfer.logic.atoms import Atom, LiftedAtom, Predicate
from dominfer.logic.domain import Domain
from dominfer.logic.problem import Problem
from dominfer.logic.terms import ROOT_TYPE, Object, Parameter, Type

_REQUIREMENTS = ("STRIPS", "TYPING", "NEG_PRECONDITION")


def _pddl() -> Any:
    # Imported lazily: the pddl library builds its lark parsers at import time.
    import pddl.action
    import pddl.core
    import pddl.formatter
    import pddl.logic.base
    import pddl.logic.predicates
    import pddl.logic.terms
    import pddl.requirements

    return pddl


def _variables(params: Iterable[Parameter], typed: bool) -> list[Any]:
    # In a typed domain every term is written with its type, "- object" included: the pddl
    # library prints an untyped term bare, and "?a ?b - t" would then make ?a a t.
    lib = _pddl()
    return [lib.logic.terms.Variable(p.name, [p.type] if typed else None) for p in params]


def _conjunction(positive: Iterable[Any], negative: Iterable[Any] = ()) -> Any:
    lib = _pddl()
    parts = list(positive) + [lib.logic.base.Not(a) for a in negative]
    return lib.logic.base.And(*parts)


def _lifted(atom: LiftedAtom) -> Any:
    lib = _pddl()
    return lib.logic.predicates.Predicate(
        atom.predicate, *(lib.logic.terms.Variable(v) for v in atom.variables)
    )


def _ground(atom: Atom) -> Any:
    lib = _pddl()
    return lib.logic.predicates.Predicate(
        atom.predicate, *(lib.logic.terms.Constant(o) for o in atom.objects)
    )


def _requirements(negative: bool) -> list[Any]:
    req = _pddl().requirements.Requirements
    names = _REQUIREMENTS if negative else _REQUIREMENTS[:2]
    return [getattr(req, n) for n in names]


def domain_to_pddl(domain: Domain) -> str:
    """The domain as PDDL text, in a deterministic order."""
    lib = _pddl()
    typed = len(domain.types.types) > 1
    predicates = [
        lib.logic.predicates.Predicate(p.name, *_variables(p.parameters, typed))
        for p in domain.sorted_predicates()
    ]
    actions = [
        lib.action.Action(
            a.name,
            _variables(a.parameters, typed),
            precondition=_conjunction(
                map(_lifted, sorted(a.preconditions)),
                map(_lifted, sorted(a.negative_preconditions)),
            ),
            effect=_conjunction(
                map(_lifted, sorted(a.add_effects)), map(_lifted, sorted(a.delete_effects))
            ),
        )
        for a in domain.sorted_actions()
    ]
    # Declaring the root lets the library accept "- object" terms; it prints no line for it.
    types: dict[str, str | None] = {t.name: t.parent for t in domain.types.sorted()}
    if not typed:
        types = {}
    try:
        pd = lib.core.Domain(
            domain.name,
            requirements=_requirements(negative=True),
            types=types,
            predicates=predicates,
            actions=actions,
        )
    except Exception as exc:  # the pddl library raises its own types
        raise PDDLError(f"cannot write domain {domain.name}: {exc}") from exc
    return str(lib.formatter.domain_to_string(pd)) + "\n"


def problem_to_pddl(problem: Problem) -> str:
    """The problem as PDDL text, in a deterministic order."""
    lib = _pddl()
    objects = [lib.logic.terms.Constant(o.name, o.type) for o in problem.sorted_objects()]
    goal = _conjunction(
        map(_ground, sorted(problem.goal)), map(_ground, sorted(problem.negative_goal))
    )
    try:
        pp = lib.core.Problem(
            problem.name,
            domain_name=problem.domain_name,
            requirements=_requirements(negative=bool(problem.negative_goal)),
            objects=objects,
            init=[_ground(a) for a in sorted(problem.init)],
            goal=goal,
        )
    except Exception as exc:
        raise PDDLError(f"cannot write problem {problem.name}: {exc}") from exc
    return str(lib.formatter.problem_to_string(pp)) + "\n"


# --- parsing -----------------------------------------------------------------------------------


# pddl 0.5 refuses "?x - object" (it knows "object" only as the implicit root of :types), though
# it is valid PDDL and Fast Downward reads it. Before parsing, such terms are given a stand-in
# type declared under the root, which is mapped back to "object" afterwards.
_ROOT_ALIAS = "dominfer-root-object"
_TYPED_ROOT = re.compile(r"-\s+object(?![\w-])")


def _section(text: str, keyword: str) -> tuple[int, int] | None:
    """The span of the parenthesised section that starts with ``keyword``, or None."""
    match = re.search(r"\(\s*" + re.escape(keyword) + r"(?![\w-])", text)
    if match is None:
        return None
    depth = 0
    for i in range(match.start(), len(text)):
        if text[i] == "(":
            depth += 1
        elif text[i] == ")":
            depth -= 1
            if depth == 0:
                return match.start(), i + 1
    return None


def _alias_root_type(text: str, kind: str) -> str:
    types = _section(text, ":types") if kind == "domain" else None
    start = types[1] if types is not None else 0  # the :types section itself stays as it is
    if not _TYPED_ROOT.search(text, start):
        return text
    body = _TYPED_ROOT.sub(f"- {_ROOT_ALIAS}", text[start:])
    if kind == "problem":
        return body
    if types is not None:
        return text[: start - 1] + f" {_ROOT_ALIAS})" + body
    anchor = _section(text, ":requirements")
    if anchor is None:  # "- object" without :typing: let the parser say what is wrong
        return text
    rest = _TYPED_ROOT.sub(f"- {_ROOT_ALIAS}", text[anchor[1] :])
    return text[: anchor[1]] + f" (:types {_ROOT_ALIAS})" + rest


_parsers = threading.local()


def _parser(kind: str) -> Any:
    """This thread's parser for ``kind``: building one takes a good part of a second."""
    cached = getattr(_parsers, kind, None)
    if cached is None:
        if kind == "domain":
            from pddl.parser.domain import DomainParser as Parser
        else:
            from pddl.parser.problem import ProblemParser as Parser
        cached = Parser()
        setattr(_parsers, kind, cached)
    return cached


def _parse_fresh_on_failure(text: str, kind: str) -> Any:
    try:
        return _parser(kind)(text)
    except BaseException:
        # the pddl library's parser keeps state from a failed parse: build a fresh one next time
        setattr(_parsers, kind, None)
        raise


def _parse(text: str, source: str | Path, kind: str) -> Any:
    from lark.exceptions import UnexpectedInput

    prepared = _alias_root_type(text.lower(), kind)
    try:
        return _parse_fresh_on_failure(prepared, kind)
    except UnexpectedInput as exc:
        context = exc.get_context(prepared).rstrip("\n")
        raise PDDLError(
            f"{kind} does not parse: unexpected {_describe(exc)}",
            source,
            line=exc.line if exc.line > 0 else None,
            column=exc.column if exc.column > 0 else None,
            context=context,
        ) from exc
    except Exception as exc:  # lark and pddl raise validation errors of their own types
        line = getattr(exc, "line", None)
        raise PDDLError(f"{kind} is not valid: {exc}", source, line=line) from exc


def _describe(exc: Any) -> str:
    token = getattr(exc, "token", None)
    if token is not None:
        return f"{str(token)!r}" if str(token) else "end of file"
    char = getattr(exc, "char", None)
    return f"character {char!r}" if char is not None else "input"


def _type_of(term: Any) -> str:
    tags = sorted(term.type_tags)
    if len(tags) > 1:
        raise LogicError(f"{term.name} has several types {tags}; 'either' types are unsupported")
    return str(tags[0]) if tags and tags[0] != _ROOT_ALIAS else ROOT_TYPE


def _literals(formula: Any, what: str) -> tuple[list[Any], list[Any]]:
    """Split a conjunction of literals into its positive and negated atoms."""
    lib = _pddl()
    if formula is None:
        return [], []
    parts = list(formula.operands) if isinstance(formula, lib.logic.base.And) else [formula]
    pos, neg = [], []
    for part in parts:
        if isinstance(part, lib.logic.base.Not) and isinstance(
            part.argument, lib.logic.predicates.Predicate
        ):
            neg.append(part.argument)
        elif isinstance(part, lib.logic.predicates.Predicate):
            pos.append(part)
        else:
            raise LogicError(
                f"{what} contains {part}, which is not a literal",
                hint="only STRIPS conjunctions of literals are supported",
            )
    return pos, neg


def _lift(atom: Any, where: str) -> LiftedAtom:
    lib = _pddl()
    for t in atom.terms:
        if not isinstance(t, lib.logic.terms.Variable):
            raise LogicError(f"{atom} uses constant {t.name}; constants are unsupported", where)
    return LiftedAtom(atom.name, tuple(t.name for t in atom.terms))


def _groundatom(atom: Any) -> Atom:
    return Atom(atom.name, tuple(t.name for t in atom.terms))


def domain_from_pddl(text: str, source: str | Path = "<string>") -> Domain:
    """Parse PDDL domain text into a :class:`Domain`; errors name ``source`` and the line."""
    parsed = _parse(text, source, "domain")
    try:
        if parsed.constants:
            raise LogicError("domain constants are unsupported")
        types = [
            Type(name, parent or ROOT_TYPE)
            for name, parent in parsed.types.items()
            if name != _ROOT_ALIAS
        ]
        predicates = [
            Predicate(p.name, tuple(Parameter(t.name, _type_of(t)) for t in p.terms))
            for p in parsed.predicates
        ]
        for p in predicates:
            check_not_reserved(p.name, "predicate")
        actions = []
        for a in parsed.actions:
            check_not_reserved(a.name, "action")
            where = f"action {a.name}"
            pre_pos, pre_neg = _literals(a.precondition, f"the precondition of {a.name}")
            add, delete = _literals(a.effect, f"the effect of {a.name}")
            actions.append(
                Action(
                    a.name,
                    tuple(Parameter(v.name, _type_of(v)) for v in a.parameters),
                    frozenset(_lift(x, where) for x in pre_pos),
                    frozenset(_lift(x, where) for x in pre_neg),
                    frozenset(_lift(x, where) for x in add),
                    frozenset(_lift(x, where) for x in delete),
                )
            )
        return Domain(parsed.name, types, predicates, actions)
    except DominferError as exc:
        raise PDDLError(str(exc), source, line=_line_of(text, exc)) from exc


def problem_from_pddl(text: str, source: str | Path = "<string>") -> Problem:
    """Parse PDDL problem text into a :class:`Problem`; errors name ``source`` and the line."""
    lib = _pddl()
    parsed = _parse(text, source, "problem")
    try:
        init = []
        for lit in parsed.init:
            if not isinstance(lit, lib.logic.predicates.Predicate):
                raise LogicError(f"init contains {lit}; only positive atoms are supported")
            init.append(_groundatom(lit))
        goal_pos, goal_neg = _literals(parsed.goal, "the goal")
        return Problem(
            parsed.name,
            parsed.domain_name,
            (Object(o.name, _type_of(o)) for o in parsed.objects),
            init,
            map(_groundatom, goal_pos),
            map(_groundatom, goal_neg),
        )
    except DominferError as exc:
        raise PDDLError(str(exc), source, line=_line_of(text, exc)) from exc


def _line_of(text: str, exc: DominferError) -> int | None:
    """Best guess of the line an error is about: the first line that mentions its subject."""
    subject = getattr(exc, "subject", "")
    if not subject:
        return None
    needle = subject.lower()
    for lineno, line in enumerate(text.lower().splitlines(), start=1):
        if needle in line.replace("(", " ").replace(")", " ").split():
            return lineno
    return None


# --- files -------------------------------------------------------------------------------------


def _read(path: str | Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise PDDLError(f"cannot read file: {exc.strerror}", path) from exc
    except UnicodeDecodeError as exc:
        raise PDDLError(f"not a UTF-8 text file: {exc.reason}", path) from exc


def read_domain(path: str | Path) -> Domain:
    """Read a PDDL domain file."""
    return domain_from_pddl(_read(path), path)


def read_problem(path: str | Path) -> Problem:
    """Read a PDDL problem file."""
    return problem_from_pddl(_read(path), path)


def write_domain(path: str | Path, domain: Domain) -> None:
    """Write a domain as PDDL, atomically."""
    atomic_write_text(path, domain_to_pddl(domain))


def write_problem(path: str | Path, problem: Problem) -> None:
    """Write a problem as PDDL, atomically."""
    atomic_write_text(path, problem_to_pddl(problem))
