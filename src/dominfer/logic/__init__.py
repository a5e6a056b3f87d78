"""The symbolic core: types, predicates, atoms, actions, domains, problems, plans and PDDL."""

from dominfer.logic.action import Action, GroundAction, GroundOperator, State
from dominfer.logic.atoms import Atom, LiftedAtom, Predicate
from dominfer.logic.domain import Domain
from dominfer.logic.plan import Plan
from dominfer.logic.problem import Problem
from dominfer.logic.terms import ROOT_TYPE, Object, Parameter, Type, TypeHierarchy

__all__ = [
    "ROOT_TYPE",
    "Action",
    "Atom",
    "Domain",
    "GroundAction",
    "GroundOperator",
    "LiftedAtom",
    "Object",
    "Parameter",
    "Plan",
    "Predicate",
    "Problem",
    "State",
    "Type",
    "TypeHierarchy",
]
