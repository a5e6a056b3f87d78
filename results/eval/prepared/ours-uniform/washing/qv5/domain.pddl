(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (cleaned ?a - movable)  (hand_empty) (holding ?a - movable)  (on_table ?a - movable))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (hand_empty) (on_table ?o))
        :effect (and (holding ?o) (not (hand_empty)) (not (on_table ?o)))
    )
     (:action put_in_sink
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (hand_empty) (not (holding ?o)))
    )
     (:action wash
        :parameters (?o - movable)
        :precondition (and (hand_empty) (not (on_table ?o)))
        :effect (cleaned ?o)
    )
)
