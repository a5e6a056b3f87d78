; Reference domain for cook-and-plate (composed): food is grilled, then served on a plate.
(define (domain cook_and_plate)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on ?a - movable ?b - support) (on_table ?a - movable) (on_stove ?a - movable)
                 (cooked ?a - movable) (clear ?a - support) (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action pick__from_stove
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_stove ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_stove ?o)) (not (hand_empty))))
    (:action put_on_stove
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (on_stove ?o) (hand_empty) (not (holding ?o))))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (on_stove ?o) (hand_empty) (not (cooked ?o)))
        :effect (cooked ?o))
    (:action stack
        :parameters (?o - movable ?u - support)
        :precondition (and (holding ?o) (clear ?u) (cooked ?o))
        :effect (and (on ?o ?u) (hand_empty) (not (holding ?o)) (not (clear ?u)))))
