; Reference domain for stacking and unstacking: the 4-operator blocksworld in the vocabulary's
; terms. Hand-written; it drives the demonstrator and checks results in tests, and is never an
; input to inference. Effects list exactly what the classifiers see change: holding o leaves
; clear(o) true (nothing rests on it).
(define (domain blocksworld)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on ?a - movable ?b - support) (on_table ?a - movable) (clear ?a - support)
                 (holding ?a - movable) (hand_empty))
    (:action pick
        :parameters (?o - movable)
        :precondition (and (clear ?o) (on_table ?o) (hand_empty))
        :effect (and (holding ?o) (not (on_table ?o)) (not (hand_empty))))
    (:action put_down
        :parameters (?o - movable)
        :precondition (holding ?o)
        :effect (and (on_table ?o) (hand_empty) (not (holding ?o))))
    (:action stack
        :parameters (?o - movable ?u - support)
        :precondition (and (holding ?o) (clear ?u))
        :effect (and (on ?o ?u) (hand_empty) (not (holding ?o)) (not (clear ?u))))
    (:action unstack
        :parameters (?o - movable ?u - support)
        :precondition (and (on ?o ?u) (clear ?o) (hand_empty))
        :effect (and (holding ?o) (clear ?u) (not (on ?o ?u)) (not (hand_empty)))))
