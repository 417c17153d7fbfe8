"""The skill executors: how the Panda carries out each skill in the simulation.

One module per skill (`pick_and_place`, `opening`, `pouring`, `scooping`; `grasping` is what
they share, `base` what every executor is given). Executors are found by skill IRI in `registry`: the
bundled ones are listed there as "module:function" and imported when a step first needs them,
so nothing is imported for its side effects. A skill you add to the ontology plans without
code; to execute it, write `def my_skill(run: Execution, step: Step) -> None` (raise
SkillFailure when it does not work) and register it with one call:

    from kgoal.simulation.skills.registry import register
    register(EX.MySkill, my_skill, carries=("object",), feasible=my_check)

`carries` names the parameters whose entities the executor may move; anything else that moves
further than the skill's kg:disturbanceTolerance, or tips over, is reported as knocked.
`feasible(scene, panda, step) -> str | None` says beforehand, by inverse kinematics alone, why
the step cannot be carried out (None: it can); `kgoal.simulation.feasibility.check_plan` asks
it for every step of a plan (a bundled module's `feasible` function is found by that name).
"""
