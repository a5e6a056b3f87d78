(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (hand_empty) (holding ?a - movable)  (in_region ?a - movable ?r - region))
    (:action pick
        :parameters (?o - movable)
        :precondition (hand_empty)
        :effect (and (holding ?o) (not (hand_empty)))
    )
     (:action place
        :parameters (?o - movable ?r - region)
        :precondition (holding ?o)
        :effect (and (hand_empty) (in_region ?o ?r) (not (holding ?o)))
    )
)
