(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (drawn ?p - paper)  (hand_empty) (holding ?a - movable))
    (:action draw
        :parameters (?pen - pen ?paper - paper)
        :precondition (holding ?pen)
        :effect (drawn ?paper)
    )
     (:action pick
        :parameters (?o - movable)
        :precondition (hand_empty)
        :effect (and (holding ?o) (not (hand_empty)))
    )
)
