; Reference domain for grilling: food is cooked on the stove, whose top is above the table.
(define (domain grilling)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (on_stove ?a - movable) (cooked ?a - movable)
                 (clear ?a - support) (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action put_on_stove
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (on_stove ?o) (hand_empty) (not (holding ?o))))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (on_stove ?o) (hand_empty) (not (cooked ?o)))
        :effect (cooked ?o)))
