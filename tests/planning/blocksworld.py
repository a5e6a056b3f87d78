"""The classic 4-operator blocksworld, built in code, and random problems over it.

Test oracle only: a hand-written reference domain (pick-up, put-down, stack, unstack over clear,
on, ontable, holding and handempty) that Fast Downward must solve.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Sequence

from dominfer.logic import Action, Atom, Domain, LiftedAtom, Object, Parameter, Predicate, Problem
from dominfer.logic import Type as PddlType

DOMAIN_NAME = "blocksworld"
BLOCK = "block"

Tower = Sequence[str]
"""Blocks bottom to top: ``("a", "b")`` is b on a, a on the table."""


def _lit(predicate: str, *variables: str) -> LiftedAtom:
    return LiftedAtom(predicate, variables)


def blocksworld_domain() -> Domain:
    """The 4-operator blocksworld with typed blocks and one hand."""
    x, y = Parameter("x", BLOCK), Parameter("y", BLOCK)
    predicates = [
        Predicate("on", (x, y)),
        Predicate("ontable", (x,)),
        Predicate("clear", (x,)),
        Predicate("holding", (x,)),
        Predicate("handempty"),
    ]
    actions = [
        Action(
            "pick-up",
            (x,),
            preconditions={_lit("clear", "x"), _lit("ontable", "x"), _lit("handempty")},
            add_effects={_lit("holding", "x")},
            delete_effects={_lit("clear", "x"), _lit("ontable", "x"), _lit("handempty")},
        ),
        Action(
            "put-down",
            (x,),
            preconditions={_lit("holding", "x")},
            add_effects={_lit("clear", "x"), _lit("ontable", "x"), _lit("handempty")},
            delete_effects={_lit("holding", "x")},
        ),
        Action(
            "stack",
            (x, y),
            preconditions={_lit("holding", "x"), _lit("clear", "y")},
            add_effects={_lit("on", "x", "y"), _lit("clear", "x"), _lit("handempty")},
            delete_effects={_lit("holding", "x"), _lit("clear", "y")},
        ),
        Action(
            "unstack",
            (x, y),
            preconditions={_lit("on", "x", "y"), _lit("clear", "x"), _lit("handempty")},
            add_effects={_lit("holding", "x"), _lit("clear", "y")},
            delete_effects={_lit("on", "x", "y"), _lit("clear", "x"), _lit("handempty")},
        ),
    ]
    return Domain(DOMAIN_NAME, [PddlType(BLOCK)], predicates, actions)


def block_names(n_blocks: int) -> list[str]:
    """``b1`` … ``bN``."""
    return [f"b{i}" for i in range(1, n_blocks + 1)]


def tower_atoms(towers: Sequence[Tower]) -> set[Atom]:
    """The atoms that describe ``towers`` exactly: ontable, on and clear (not the hand)."""
    atoms: set[Atom] = set()
    for tower in towers:
        if not tower:
            continue
        atoms.add(Atom("ontable", (tower[0],)))
        atoms.update(Atom("on", (upper, lower)) for lower, upper in itertools.pairwise(tower))
        atoms.add(Atom("clear", (tower[-1],)))
    return atoms


def random_towers(blocks: Sequence[str], rng: random.Random) -> list[list[str]]:
    """A random arrangement of ``blocks`` into towers."""
    order = list(blocks)
    rng.shuffle(order)
    towers: list[list[str]] = []
    for block in order:
        if towers and rng.random() < 0.7:
            rng.choice(towers).append(block)
        else:
            towers.append([block])
    return towers


def towers_problem(
    name: str, init_towers: Sequence[Tower], goal_towers: Sequence[Tower]
) -> Problem:
    """A problem that rearranges ``init_towers`` into ``goal_towers`` (hand empty at the start).

    The goal names every ``on`` and every ``ontable`` of the goal towers.
    """
    blocks = sorted({b for tower in init_towers for b in tower})
    init = tower_atoms(init_towers) | {Atom("handempty")}
    goal = {a for a in tower_atoms(goal_towers) if a.predicate != "clear"}
    return Problem(name, DOMAIN_NAME, [Object(b, BLOCK) for b in blocks], init, goal)


def blocksworld_problem(n_blocks: int, seed: int) -> Problem:
    """Random initial towers of ``n_blocks`` blocks to be rebuilt as random goal towers."""
    if n_blocks < 1:
        raise ValueError(f"n_blocks must be at least 1, got {n_blocks}")
    rng = random.Random(f"blocksworld-{n_blocks}-{seed}")
    blocks = block_names(n_blocks)
    init = random_towers(blocks, rng)
    goal = random_towers(blocks, rng)
    while n_blocks > 1 and sorted(map(tuple, goal)) == sorted(map(tuple, init)):
        goal = random_towers(blocks, rng)  # never hand out a problem solved at the start
    return towers_problem(f"bw-{n_blocks}-{seed}", init, goal)


def sussman_anomaly() -> Problem:
    """C on A, B on the table; goal A on B on C. Its shortest plan has 6 steps (hand-checked:

    unstack c a, put-down c, pick-up b, stack b c, pick-up a, stack a b).
    """
    return towers_problem("sussman", [["a", "c"], ["b"]], [["c", "b", "a"]])


SUSSMAN_OPTIMAL_LENGTH = 6


def unsolvable_problem(n_blocks: int = 3) -> Problem:
    """A goal that needs two blocks on the same block at once: no plan exists."""
    if n_blocks < 3:
        raise ValueError(f"an unsolvable problem needs at least 3 blocks, got {n_blocks}")
    blocks = block_names(n_blocks)
    init = tower_atoms([[b] for b in blocks]) | {Atom("handempty")}
    goal = {Atom("on", (blocks[1], blocks[0])), Atom("on", (blocks[2], blocks[0]))}
    return Problem(
        f"bw-unsolvable-{n_blocks}", DOMAIN_NAME, [Object(b, BLOCK) for b in blocks], init, goal
    )


def trivial_problem() -> Problem:
    """One block on the table to be picked up: a 1-step plan (the per-call overhead)."""
    return Problem(
        "bw-trivial",
        DOMAIN_NAME,
        [Object("b1", BLOCK)],
        {Atom("ontable", ("b1",)), Atom("clear", ("b1",)), Atom("handempty")},
        {Atom("holding", ("b1",))},
    )
