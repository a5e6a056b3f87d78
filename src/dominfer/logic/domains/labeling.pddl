; Reference domain for labeling (composed): the robot holds the pen and labels each object.
(define (domain labeling)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (labeled ?a - movable) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action label
        :parameters (?pen - pen ?o - movable)
        :precondition (and (holding ?pen) (on_table ?o) (not (labeled ?o)))
        :effect (labeled ?o)))
