(define (domain inferred)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        fixture support - object
        bin region sink stove table - fixture
        movable peg - support
        block disk food paper pen plate - movable
    )
    (:predicates (clear ?a - support)  (hand_empty) (holding ?a - movable)  (on ?a - movable ?b - support))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (hand_empty))
        :effect (and (holding ?o) (not (hand_empty)))
    )
     (:action stack
        :parameters (?o - movable ?u - support)
        :precondition (and (clear ?o) (clear ?u) (holding ?o))
        :effect (and (hand_empty) (on ?o ?u) (not (clear ?u)) (not (holding ?o)))
    )
)
