; Reference domain for washing: an object is washed in the sink. The sink is a raised tray, so
; what rests in it is not on the table.
(define (domain washing)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on_table ?a - movable) (in_sink ?a - movable) (cleaned ?a - movable)
                 (clear ?a - support) (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action put_in_sink
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (in_sink ?o) (hand_empty) (not (holding ?o))))
    (:action wash
        :parameters (?o - movable)
        :precondition (and (in_sink ?o) (hand_empty) (not (cleaned ?o)))
        :effect (cleaned ?o)))
