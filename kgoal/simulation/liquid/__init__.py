"""How liquid behaves in the simulation, behind one interface (`model.LiquidModel`).

A model is chosen by name (`liquid_model("flow")`, `liquid_model("particles")`): the bundled
ones are listed in `model.BUNDLED` as "module:Class" and imported only when chosen; a model of
your own is one module with a LiquidModel subclass, made available by `register(name, Class)`.
"""
