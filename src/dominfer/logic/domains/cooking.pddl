; Reference domain for cooking: wash in the sink, then grill on the stove. Only washed food is
; cooked, and food is taken out of the sink again. An action named skill__variant
; is executed by the skill before the double underscore (here: pick from the sink).
(define (domain cooking)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (in_sink ?a - movable) (on_stove ?a - movable)
                 (cleaned ?a - movable) (cooked ?a - movable) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action pick__from_sink
        :parameters (?o - movable)
        :precondition (and (clear ?o) (in_sink ?o) (hand_empty))
        :effect (and (holding ?o) (not (in_sink ?o)) (not (hand_empty))))
    (:action put_in_sink
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (in_sink ?o) (hand_empty) (not (holding ?o))))
    (:action wash
        :parameters (?o - movable)
        :precondition (and (in_sink ?o) (hand_empty) (not (cleaned ?o)))
        :effect (cleaned ?o))
    (:action put_on_stove
        :parameters (?o - movable)
        :precondition (and (holding ?o) (cleaned ?o))
        :effect (and (on_stove ?o) (hand_empty) (not (holding ?o))))
    (:action cook
        :parameters (?o - movable)
        :precondition (and (on_stove ?o) (hand_empty) (cleaned ?o) (not (cooked ?o)))
        :effect (cooked ?o)))
