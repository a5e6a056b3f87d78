; Reference domain of the fruit_bowl plugin task: pick each fruit, put it in its bowl.
; The types section declares the types this domain names (dominfer adds the rest).
(define (domain fruit_bowl)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable - support
        fruit - movable
        bowl - fixture
    )
    (:predicates (on_table ?a - movable) (in_bowl ?o - movable ?b - bowl) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action put_in_bowl
        :parameters (?o - movable ?b - bowl)
        :precondition (holding ?o)
        :effect (and (in_bowl ?o ?b) (hand_empty) (not (holding ?o)))))
