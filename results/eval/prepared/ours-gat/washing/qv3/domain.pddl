(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (cleaned ?a - movable)  (hand_empty) (holding ?a - movable)  (in_sink ?a - movable))
    (:action pick
        :parameters (?o - movable)
        :precondition (hand_empty)
        :effect (and (holding ?o) (not (hand_empty)))
    )
     (:action put_in_sink
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (hand_empty) (in_sink ?o) (not (holding ?o)))
    )
     (:action wash
        :parameters (?o - movable)
        :precondition (and (hand_empty) (in_sink ?o))
        :effect (cleaned ?o)
    )
)
