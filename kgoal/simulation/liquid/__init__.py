"""How liquid behaves in the simulation, behind one interface (`model.LiquidModel`).

A model is chosen by name (`registry.liquid_model("flow")`, `"particles"`); `build_scene`
picks "particles" with `particles=True` (the CLI's `--particles`) and "flow" otherwise. A model
of your own is one module with a LiquidModel subclass (with a `name`), made available by
`registry.register(MyModel)`; the pouring skill then needs a pour phase for it
(`kgoal.simulation.skills.pouring.PHASES`).
"""
