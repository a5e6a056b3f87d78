; Reference domain for the Towers of Hanoi: the classic encoding, where a peg's base is a support
; like a disk and every disk is smaller than every peg.
(define (domain hanoi)
    (:requirements :strips :typing :negative-preconditions)
    (:types
        support fixture - object
        movable peg - support
        block food plate pen paper disk - movable
        table region sink stove bin - fixture
    )
    (:predicates (on ?a - movable ?b - support) (clear ?a - support) (smaller ?a - movable ?b - support)
                 (holding ?a - movable) (hand_empty))
    (:action unstack
        :parameters (?o - movable ?u - support)
        :precondition (and (on ?o ?u) (clear ?o) (hand_empty))
        :effect (and (holding ?o) (clear ?u) (not (on ?o ?u)) (not (hand_empty))))
    (:action stack
        :parameters (?o - movable ?u - support)
        :precondition (and (holding ?o) (clear ?u) (smaller ?o ?u))
        :effect (and (on ?o ?u) (hand_empty) (not (holding ?o)) (not (clear ?u)))))
