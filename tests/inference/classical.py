"""Classical planning domains as test oracles for action-model learning, and traces over them.

Five domains, each with a problem factory: the 4-operator blocksworld (``tests/planning``), the
typed gripper of ``tests/conftest.py`` (negative preconditions, a subtype), Towers of Hanoi
(untyped, a static ``smaller`` relation), logistics (a type hierarchy, static ``in-city``, actions
that the true domain allows with repeated arguments such as ``drive-truck(t, l, l, c)``) and
lights (negative preconditions, one of which, ``(not (broken ?l))``, is on an atom the action
never adds). All but the first two are written as PDDL and read with :mod:`dominfer.logic.pddl_io`.

Traces are :class:`SymbolicTrajectory` values: random walks (a uniformly chosen applicable ground
action per step, repeated arguments included) and Fast Downward plans replayed in the true domain.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from dominfer.logic import Atom, Domain, GroundAction, GroundOperator, Object, Plan, Problem, State
from dominfer.logic.pddl_io import domain_from_pddl
from dominfer.logic.trajectory_file import SymbolicTrajectory
from dominfer.planning import PlannerConfig, solve
from tests.conftest import gripper_domain
from tests.planning.blocksworld import blocksworld_domain, blocksworld_problem

HANOI_PDDL = """
(define (domain hanoi)
  (:requirements :strips)
  (:predicates (clear ?x) (on ?x ?y) (smaller ?x ?y))
  ; (smaller ?x ?y): ?y is smaller than ?x, as in the IPC domain
  (:action move
    :parameters (?disc ?from ?to)
    :precondition (and (smaller ?to ?disc) (on ?disc ?from) (clear ?disc) (clear ?to))
    :effect (and (clear ?from) (on ?disc ?to) (not (on ?disc ?from)) (not (clear ?to)))))
"""

LIGHTS_PDDL = """
(define (domain lights)
  (:requirements :strips :typing :negative-preconditions)
  (:types switch light)
  (:predicates (wired ?s - switch ?l - light) (up ?s - switch) (lit ?l - light)
               (broken ?l - light))
  (:action flip-up
    :parameters (?s - switch ?l - light)
    :precondition (and (wired ?s ?l) (not (up ?s)) (not (lit ?l)) (not (broken ?l)))
    :effect (and (up ?s) (lit ?l)))
  (:action flip-down
    :parameters (?s - switch ?l - light)
    :precondition (and (wired ?s ?l) (up ?s) (lit ?l))
    :effect (and (not (up ?s)) (not (lit ?l))))
  (:action repair
    :parameters (?l - light)
    :precondition (broken ?l)
    :effect (not (broken ?l))))
"""


LOGISTICS_PDDL = """
(define (domain logistics)
  (:requirements :strips :typing)
  (:types truck airplane - vehicle
          package vehicle - physobj
          airport location - place
          city place physobj - object)
  (:predicates (in-city ?loc - place ?city - city) (at ?obj - physobj ?loc - place)
               (in ?pkg - package ?veh - vehicle))
  (:action load-truck
    :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (at ?pkg ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?truck)))
  (:action load-airplane
    :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (at ?pkg ?loc) (at ?airplane ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?airplane)))
  (:action unload-truck
    :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (in ?pkg ?truck))
    :effect (and (not (in ?pkg ?truck)) (at ?pkg ?loc)))
  (:action unload-airplane
    :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (in ?pkg ?airplane) (at ?airplane ?loc))
    :effect (and (not (in ?pkg ?airplane)) (at ?pkg ?loc)))
  (:action drive-truck
    :parameters (?truck - truck ?loc-from - place ?loc-to - place ?city - city)
    :precondition (and (at ?truck ?loc-from) (in-city ?loc-from ?city) (in-city ?loc-to ?city))
    :effect (and (not (at ?truck ?loc-from)) (at ?truck ?loc-to)))
  (:action fly-airplane
    :parameters (?airplane - airplane ?loc-from - airport ?loc-to - airport)
    :precondition (at ?airplane ?loc-from)
    :effect (and (not (at ?airplane ?loc-from)) (at ?airplane ?loc-to))))
"""


FERRY_PDDL = """
(define (domain ferry)
  (:requirements :strips :typing)
  (:types car location)
  (:predicates (at-ferry ?l - location) (at ?c - car ?l - location) (empty-ferry) (on ?c - car))
  (:action sail
    :parameters (?from - location ?to - location)
    :precondition (at-ferry ?from)
    :effect (and (at-ferry ?to) (not (at-ferry ?from))))
  (:action board
    :parameters (?car - car ?loc - location)
    :precondition (and (at ?car ?loc) (at-ferry ?loc) (empty-ferry))
    :effect (and (on ?car) (not (at ?car ?loc)) (not (empty-ferry))))
  (:action debark
    :parameters (?car - car ?loc - location)
    :precondition (and (on ?car) (at-ferry ?loc))
    :effect (and (at ?car ?loc) (empty-ferry) (not (on ?car)))))
"""

GRIPPER_IPC_PDDL = """
(define (domain gripper-strips)
  (:requirements :strips :typing)
  (:types room ball gripper)
  (:predicates (at-robby ?r - room) (at ?b - ball ?r - room) (free ?g - gripper)
               (carry ?b - ball ?g - gripper))
  (:action move
    :parameters (?from - room ?to - room)
    :precondition (at-robby ?from)
    :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick
    :parameters (?obj - ball ?room - room ?gripper - gripper)
    :precondition (and (at ?obj ?room) (at-robby ?room) (free ?gripper))
    :effect (and (carry ?obj ?gripper) (not (at ?obj ?room)) (not (free ?gripper))))
  (:action drop
    :parameters (?obj - ball ?room - room ?gripper - gripper)
    :precondition (and (carry ?obj ?gripper) (at-robby ?room))
    :effect (and (at ?obj ?room) (free ?gripper) (not (carry ?obj ?gripper)))))
"""

DEPOTS_PDDL = """
(define (domain depots)
  (:requirements :strips :typing)
  (:types place locatable - object
          depot distributor - place
          truck hoist surface - locatable
          pallet crate - surface)
  (:predicates (at ?x - locatable ?y - place) (on ?x - crate ?y - surface)
               (in ?x - crate ?y - truck) (lifting ?x - hoist ?y - crate)
               (available ?x - hoist) (clear ?x - surface))
  (:action drive
    :parameters (?x - truck ?y - place ?z - place)
    :precondition (at ?x ?y)
    :effect (and (not (at ?x ?y)) (at ?x ?z)))
  (:action lift
    :parameters (?x - hoist ?y - crate ?z - surface ?p - place)
    :precondition (and (at ?x ?p) (available ?x) (at ?y ?p) (on ?y ?z) (clear ?y))
    :effect (and (not (at ?y ?p)) (lifting ?x ?y) (not (clear ?y)) (not (available ?x))
                 (clear ?z) (not (on ?y ?z))))
  (:action drop
    :parameters (?x - hoist ?y - crate ?z - surface ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (clear ?z) (lifting ?x ?y))
    :effect (and (available ?x) (not (lifting ?x ?y)) (at ?y ?p) (not (clear ?z)) (clear ?y)
                 (on ?y ?z)))
  (:action load
    :parameters (?x - hoist ?y - crate ?z - truck ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (lifting ?x ?y))
    :effect (and (not (lifting ?x ?y)) (in ?y ?z) (available ?x)))
  (:action unload
    :parameters (?x - hoist ?y - crate ?z - truck ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (available ?x) (in ?y ?z))
    :effect (and (not (in ?y ?z)) (not (available ?x)) (lifting ?x ?y))))
"""


def logistics_domain() -> Domain:
    """Typed logistics: trucks within cities, airplanes between airports, packages carried."""
    return domain_from_pddl(LOGISTICS_PDDL, "<logistics>")


def logistics_problem(n_cities: int, n_packages: int, seed: int = 0) -> Problem:
    """Cities of an airport and a location with a truck each, one airplane per two cities;
    packages at random places, to be delivered to other random places."""
    rng = random.Random(f"logistics-{n_cities}-{n_packages}-{seed}")
    objects: list[Object] = []
    init: set[Atom] = set()
    places: list[str] = []
    airports: list[str] = []
    for c in range(n_cities):
        city, airport, loc, truck = f"city{c}", f"airport{c}", f"loc{c}", f"truck{c}"
        objects += [Object(city, "city"), Object(airport, "airport"), Object(loc, "location")]
        objects.append(Object(truck, "truck"))
        init |= {Atom("in-city", (airport, city)), Atom("in-city", (loc, city))}
        init.add(Atom("at", (truck, rng.choice([airport, loc]))))
        places += [airport, loc]
        airports.append(airport)
    for a in range(max(1, n_cities // 2)):
        objects.append(Object(f"plane{a}", "airplane"))
        init.add(Atom("at", (f"plane{a}", rng.choice(airports))))
    goal: set[Atom] = set()
    for p in range(n_packages):
        objects.append(Object(f"pkg{p}", "package"))
        start, end = rng.sample(places, 2)
        init.add(Atom("at", (f"pkg{p}", start)))
        goal.add(Atom("at", (f"pkg{p}", end)))
    return Problem(f"logistics-{n_cities}-{n_packages}-{seed}", "logistics", objects, init, goal)


def hanoi_domain() -> Domain:
    """Towers of Hanoi, untyped: discs and pegs are both objects."""
    return domain_from_pddl(HANOI_PDDL, "<hanoi>")


def lights_domain() -> Domain:
    """Switches wired to lights; a broken light must be repaired before it can be lit."""
    return domain_from_pddl(LIGHTS_PDDL, "<lights>")


def hanoi_problem(n_discs: int, seed: int = 0) -> Problem:
    """All ``n_discs`` discs on a random peg, to be moved to another random peg."""
    rng = random.Random(f"hanoi-{n_discs}-{seed}")
    pegs = ["p1", "p2", "p3"]
    start, goal = rng.sample(pegs, 2)
    discs = [f"d{i}" for i in range(1, n_discs + 1)]  # d1 the smallest

    def tower(peg: str) -> set[Atom]:
        below = [peg, *reversed(discs)]
        return {Atom("on", (upper, lower)) for lower, upper in itertools.pairwise(below)}

    init = tower(start) | {Atom("clear", (discs[0],))}
    init |= {Atom("clear", (p,)) for p in pegs if p != start}
    init |= {Atom("smaller", (p, d)) for p in pegs for d in discs}
    init |= {Atom("smaller", (b, a)) for a, b in itertools.combinations(discs, 2)}
    objects = [Object(o) for o in (*pegs, *discs)]
    return Problem(f"hanoi-{n_discs}-{seed}", "hanoi", objects, init, tower(goal))


def gripper_random_problem(n_balls: int, n_rooms: int, seed: int = 0) -> Problem:
    """Balls (every other one heavy) in random rooms, to be carried to other random rooms."""
    rng = random.Random(f"gripper-{n_balls}-{n_rooms}-{seed}")
    rooms = [f"room{i}" for i in range(n_rooms)]
    balls = [Object(f"ball{i}", "heavy_ball" if i % 2 else "ball") for i in range(n_balls)]
    init = {Atom("at_robot", (rng.choice(rooms),)), Atom("free")}
    init |= {Atom("connected", (a, b)) for a, b in itertools.permutations(rooms, 2)}
    init |= {Atom("at", (b.name, rng.choice(rooms))) for b in balls}
    goal = {Atom("at", (b.name, rng.choice(rooms))) for b in balls}
    objects = [*balls, *(Object(r, "room") for r in rooms)]
    return Problem(f"gripper-{n_balls}-{n_rooms}-{seed}", "gripper", objects, init, goal)


def lights_problem(n_lights: int, seed: int = 0, broken: bool = True) -> Problem:
    """Each switch wired to one light; some lights broken (if ``broken``), some already lit; the
    goal: every light lit."""
    rng = random.Random(f"lights-{n_lights}-{seed}-{broken}")
    lights = [f"light{i}" for i in range(n_lights)]
    switches = [f"switch{i}" for i in range(n_lights)]
    wiring = list(lights)
    rng.shuffle(wiring)
    init: set[Atom] = set()
    for s, light in zip(switches, wiring, strict=True):
        init.add(Atom("wired", (s, light)))
        if broken and rng.random() < 0.4:
            init.add(Atom("broken", (light,)))
        elif rng.random() < 0.3:
            init |= {Atom("up", (s,)), Atom("lit", (light,))}
    objects = [*(Object(s, "switch") for s in switches), *(Object(x, "light") for x in lights)]
    goal = {Atom("lit", (x,)) for x in lights}
    return Problem(f"lights-{n_lights}-{seed}", "lights", objects, init, goal)


def ferry_domain() -> Domain:
    """A ferry that carries one car at a time between locations (IPC, typed, without not-eq)."""
    return domain_from_pddl(FERRY_PDDL, "<ferry>")


def ferry_problem(n_locations: int, n_cars: int, seed: int = 0) -> Problem:
    """Cars and an empty ferry at random locations; the cars go to other random locations."""
    rng = random.Random(f"ferry-{n_locations}-{n_cars}-{seed}")
    locations = [f"loc{i}" for i in range(n_locations)]
    cars = [f"car{i}" for i in range(n_cars)]
    init = {Atom("at-ferry", (rng.choice(locations),)), Atom("empty-ferry")}
    init |= {Atom("at", (c, rng.choice(locations))) for c in cars}
    goal = {Atom("at", (c, rng.choice(locations))) for c in cars}
    objects = [*(Object(c, "car") for c in cars), *(Object(x, "location") for x in locations)]
    return Problem(f"ferry-{n_locations}-{n_cars}-{seed}", "ferry", objects, init, goal)


def gripper_ipc_domain() -> Domain:
    """The IPC gripper: a robot with two grippers carries balls between rooms; no negative
    preconditions and no connectivity (unlike the test gripper of ``tests/conftest.py``)."""
    return domain_from_pddl(GRIPPER_IPC_PDDL, "<gripper-strips>")


def gripper_ipc_problem(n_balls: int, n_rooms: int, seed: int = 0) -> Problem:
    """Balls in random rooms, both grippers free, to be carried to other random rooms."""
    rng = random.Random(f"gripper-strips-{n_balls}-{n_rooms}-{seed}")
    rooms = [f"room{i}" for i in range(n_rooms)]
    balls = [f"ball{i}" for i in range(n_balls)]
    init = {Atom("at-robby", (rng.choice(rooms),)), Atom("free", ("left",))}
    init |= {Atom("free", ("right",))} | {Atom("at", (b, rng.choice(rooms))) for b in balls}
    goal = {Atom("at", (b, rng.choice(rooms))) for b in balls}
    objects = [
        *(Object(b, "ball") for b in balls),
        *(Object(r, "room") for r in rooms),
        Object("left", "gripper"),
        Object("right", "gripper"),
    ]
    name = f"gripper-strips-{n_balls}-{n_rooms}-{seed}"
    return Problem(name, "gripper-strips", objects, init, goal)


def depots_domain() -> Domain:
    """IPC 2002 Depots: hoists stack crates on pallets and load them into trucks."""
    return domain_from_pddl(DEPOTS_PDDL, "<depots>")


def _crate_stacks(
    rng: random.Random, places: Sequence[str], crates: Sequence[str]
) -> tuple[set[Atom], dict[str, str]]:
    """Crates stacked at random on the pallets of ``places``: the on and clear atoms, and the
    place of each crate."""
    tops = {p: f"pallet-{p}" for p in places}
    atoms: set[Atom] = set()
    where: dict[str, str] = {}
    for crate in crates:
        place = rng.choice(places)
        atoms.add(Atom("on", (crate, tops[place])))
        tops[place], where[crate] = crate, place
    atoms |= {Atom("clear", (top,)) for top in tops.values()}
    return atoms, where


def depots_problem(n_depots: int, n_distributors: int, n_crates: int, seed: int = 0) -> Problem:
    """A hoist and a pallet at every place, trucks at random places, crates stacked at random;
    the goal: the crates in another random stacking (its ``on`` atoms)."""
    rng = random.Random(f"depots-{n_depots}-{n_distributors}-{n_crates}-{seed}")
    depots = [f"depot{i}" for i in range(n_depots)]
    distributors = [f"distributor{i}" for i in range(n_distributors)]
    places = [*depots, *distributors]
    crates = [f"crate{i}" for i in range(n_crates)]
    trucks = [f"truck{i}" for i in range(max(1, len(places) // 2))]
    objects = [
        *(Object(d, "depot") for d in depots),
        *(Object(d, "distributor") for d in distributors),
        *(Object(f"pallet-{p}", "pallet") for p in places),
        *(Object(f"hoist-{p}", "hoist") for p in places),
        *(Object(t, "truck") for t in trucks),
        *(Object(c, "crate") for c in crates),
    ]
    init: set[Atom] = set()
    for p in places:
        init |= {Atom("at", (f"pallet-{p}", p)), Atom("at", (f"hoist-{p}", p))}
        init.add(Atom("available", (f"hoist-{p}",)))
    init |= {Atom("at", (t, rng.choice(places))) for t in trucks}
    stacks, where = _crate_stacks(rng, places, crates)
    init |= stacks | {Atom("at", (c, p)) for c, p in where.items()}
    goal_stacks, _ = _crate_stacks(rng, places, crates)
    goal = {a for a in goal_stacks if a.predicate == "on"}
    name = f"depots-{n_depots}-{n_distributors}-{n_crates}-{seed}"
    return Problem(name, "depots", objects, init, goal)


@dataclass(frozen=True)
class Classical:
    """A domain with problem factories for training traces and for fresh, larger tests."""

    name: str
    domain: Callable[[], Domain]
    small: Callable[[int], Problem]  # seed → a small problem to record traces on
    large: Callable[[int], Problem]  # seed → a fresh, larger problem to solve with what was learned


DOMAINS = (
    Classical(
        "blocksworld",
        blocksworld_domain,
        lambda seed: blocksworld_problem(4, seed),
        lambda seed: blocksworld_problem(8, 100 + seed),
    ),
    Classical(
        "gripper",
        gripper_domain,
        lambda seed: gripper_random_problem(3, 3, seed),
        lambda seed: gripper_random_problem(8, 5, 100 + seed),
    ),
    Classical(
        "hanoi", hanoi_domain, lambda seed: hanoi_problem(3, seed), lambda s: hanoi_problem(5, s)
    ),
    Classical(
        "logistics",
        logistics_domain,
        lambda seed: logistics_problem(2, 3, seed),
        lambda seed: logistics_problem(4, 6, 100 + seed),
    ),
    Classical(
        "ferry",
        ferry_domain,
        lambda seed: ferry_problem(3, 3, seed),
        lambda seed: ferry_problem(6, 8, 100 + seed),
    ),
    Classical(
        "gripper-strips",
        gripper_ipc_domain,
        lambda seed: gripper_ipc_problem(3, 3, seed),
        lambda seed: gripper_ipc_problem(8, 4, 100 + seed),
    ),
    Classical(
        "depots",
        depots_domain,
        lambda seed: depots_problem(1, 1, 3, seed),
        lambda seed: depots_problem(2, 2, 6, 100 + seed),
    ),
    Classical(
        "lights",
        lights_domain,
        lambda seed: lights_problem(4, seed),
        lambda seed: lights_problem(10, 100 + seed),
    ),
)
BY_NAME = {d.name: d for d in DOMAINS}


# --- traces ------------------------------------------------------------------------------------


def ground_operators(domain: Domain, problem: Problem) -> list[GroundOperator]:
    """Every ground operator over objects of fitting types, repeated arguments included."""
    ops: list[GroundOperator] = []
    for action in domain.sorted_actions():
        choices = [
            [o.name for o in problem.sorted_objects() if domain.types.is_subtype(o.type, p.type)]
            for p in action.parameters
        ]
        ops.extend(action.instantiate(args) for args in itertools.product(*choices))
    return ops


def applicable(ops: Sequence[GroundOperator], state: State) -> list[GroundOperator]:
    """The operators applicable in ``state``."""
    return [op for op in ops if op.applicable(state)]


def random_walk(domain: Domain, problem: Problem, length: int, seed: int) -> SymbolicTrajectory:
    """``length`` uniformly chosen applicable steps from the problem's initial state (fewer if a
    dead end is reached)."""
    rng = random.Random(seed)
    ops = ground_operators(domain, problem)
    states = [problem.init]
    actions: list[GroundAction] = []
    for _ in range(length):
        options = applicable(ops, states[-1])
        if not options:
            break
        op = rng.choice(options)
        actions.append(op.action)
        states.append(op.apply(states[-1]))
    return SymbolicTrajectory(problem.objects, states, actions)


def plan_trace(domain: Domain, problem: Problem) -> SymbolicTrajectory:
    """The trajectory of Fast Downward's plan for ``problem``, replayed in ``domain``."""
    result = solve(domain, problem, PlannerConfig(timeout_s=60))
    if result.plan is None:
        raise RuntimeError(f"no plan for {problem.name}: {result.summary()} {result.message}")
    return trajectory_of(result.plan, domain, problem)


def trajectory_of(plan: Plan, domain: Domain, problem: Problem) -> SymbolicTrajectory:
    """The states that ``plan`` visits in ``domain`` from the problem's initial state."""
    states = plan.replay(domain, problem, check_goal=False)
    return SymbolicTrajectory(problem.objects, states, plan.steps)


def mixed_traces(classical: Classical, count: int, length: int = 30) -> list[SymbolicTrajectory]:
    """``count`` traces on small problems of ``classical``: one Fast Downward plan per five
    (rounded: none of 1, one of 3 or 5, two of 10), random walks of ``length`` steps the rest."""
    domain = classical.domain()
    plans = round(count / 5)
    traces = [
        random_walk(domain, classical.small(seed), length, seed) for seed in range(count - plans)
    ]
    traces += [plan_trace(domain, classical.small(100 + seed)) for seed in range(plans)]
    return traces


def training_traces(
    classical: Classical, walks: int = 6, length: int = 30, plans: int = 2
) -> list[SymbolicTrajectory]:
    """Random walks and Fast Downward plan traces on small problems of ``classical``."""
    domain = classical.domain()
    traces = [random_walk(domain, classical.small(seed), length, seed) for seed in range(walks)]
    traces += [plan_trace(domain, classical.small(100 + seed)) for seed in range(plans)]
    return traces
