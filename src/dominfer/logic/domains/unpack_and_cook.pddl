; Reference domain for unpack-and-cook (composed): food is taken out of the bin and grilled.
(define (domain unpack_and_cook)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (in_bin ?a - movable) (on_stove ?a - movable)
                 (cooked ?a - movable) (clear ?a - support) (holding ?a - movable) (hand_empty))
    (:action pick__from_bin
        :parameters (?o - movable)
        :precondition (and (clear ?o) (in_bin ?o) (hand_empty))
        :effect (and (holding ?o) (not (in_bin ?o)) (not (hand_empty))))
    (:action put_on_stove
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (on_stove ?o) (hand_empty) (not (holding ?o))))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (on_stove ?o) (hand_empty) (not (cooked ?o)))
        :effect (cooked ?o)))
