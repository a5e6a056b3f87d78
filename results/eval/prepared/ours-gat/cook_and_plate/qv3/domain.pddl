(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (cleaned ?a - movable)  (cooked ?a - movable)  (hand_empty) (holding ?a - movable)  (on ?a - movable ?b - support)  (on_stove ?a - movable))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (hand_empty) (on_stove ?o))
        :effect (cooked ?o)
    )
     (:action pick
        :parameters (?o - movable)
        :precondition (and (cleaned ?o) (hand_empty))
        :effect (and (holding ?o) (not (hand_empty)) (not (on_stove ?o)))
    )
     (:action put_on_stove
        :parameters (?o - movable)
        :precondition (and (cleaned ?o) (holding ?o))
        :effect (and (hand_empty) (on_stove ?o) (not (holding ?o)))
    )
     (:action stack
        :parameters (?o - movable ?u - support)
        :precondition (and (cooked ?o) (holding ?o))
        :effect (and (hand_empty) (on ?o ?u) (not (holding ?o)))
    )
)
