(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (cleaned ?a - movable)  (cooked ?a - movable)  (hand_empty) (holding ?a - movable)  (in_sink ?a - movable)  (on_stove ?a - movable))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (cleaned ?o) (hand_empty) (on_stove ?o))
        :effect (cooked ?o)
    )
     (:action pick
        :parameters (?o - movable)
        :precondition (hand_empty)
        :effect (and (holding ?o) (not (hand_empty)) (not (in_sink ?o)))
    )
     (:action put_in_sink
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (hand_empty) (in_sink ?o) (not (holding ?o)))
    )
     (:action put_on_stove
        :parameters (?o - movable)
        :precondition (and (cleaned ?o) (holding ?o))
        :effect (and (hand_empty) (on_stove ?o) (not (holding ?o)))
    )
     (:action wash
        :parameters (?o - movable)
        :precondition (and (hand_empty) (in_sink ?o))
        :effect (cleaned ?o)
    )
)
