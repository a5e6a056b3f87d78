(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (hand_empty) (holding ?a - movable)  (labeled ?a - movable))
    (:action label
        :parameters (?pen - pen ?o - movable)
        :precondition (holding ?pen)
        :effect (labeled ?o)
    )
     (:action pick
        :parameters (?o - movable)
        :precondition (hand_empty)
        :effect (and (holding ?o) (not (hand_empty)))
    )
)
