; Reference domain for table cleaning: everything on the table goes into the bin.
(define (domain table_cleaning)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (in_bin ?a - movable) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action put_in_bin
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (in_bin ?o) (hand_empty) (not (holding ?o)))))
