(define (domain blocksworld)
    (:requirements :negative-preconditions :strips :typing)
    (:types
        block - object
    )
    (:predicates (clear ?x - block)  (handempty) (holding ?x - block)  (on ?x - block ?y - block)  (ontable ?x - block))
    (:action pick-up
        :parameters (?x - block)
        :precondition (and (clear ?x) (handempty) (ontable ?x))
        :effect (and (holding ?x) (not (clear ?x)) (not (handempty)) (not (ontable ?x)))
    )
     (:action put-down
        :parameters (?x - block)
        :precondition (holding ?x)
        :effect (and (clear ?x) (handempty) (ontable ?x) (not (holding ?x)))
    )
     (:action stack
        :parameters (?x - block ?y - block)
        :precondition (and (clear ?y) (holding ?x))
        :effect (and (clear ?x) (handempty) (on ?x ?y) (not (clear ?y)) (not (holding ?x)))
    )
     (:action unstack
        :parameters (?x - block ?y - block)
        :precondition (and (clear ?x) (handempty) (on ?x ?y))
        :effect (and (clear ?y) (holding ?x) (not (clear ?x)) (not (handempty)) (not (on ?x ?y)))
    )
)
