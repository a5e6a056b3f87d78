; Reference domain for painting: the robot holds the pen and draws on each sheet of paper.
(define (domain painting)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (drawn ?p - paper) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action draw
        :parameters (?pen - pen ?paper - paper)
        :precondition (and (holding ?pen) (on_table ?paper) (not (drawn ?paper)))
        :effect (drawn ?paper)))
