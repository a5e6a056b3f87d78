; Reference domain for sorting: objects are carried into the region of their colour. Regions are
; flat mats on the table, so an object in a region is also on the table.
(define (domain sorting)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (in_region ?a - movable ?r - region) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action place
        :parameters (?o - movable ?r - region)
        :precondition (holding ?o)
        :effect (and (in_region ?o ?r) (on_table ?o) (hand_empty) (not (holding ?o)))))
