"""From difference to plan (paper III-D): actions, skills, plans, selection, verification.

Imports `check/` and `world/` and nothing above them. `planner.plan` is the entry point; it
runs a strategy named in `strategies` (`joint`: `problem`, `search`, `moves`, `heuristic`;
`paper`: the paper's procedure), on skills read from the ontology (`skills`, `steps`), with
the targets and quick proofs of unreachability they share (`targets`, `unreachable`, resting
only on what the loaded skills' effects allow: `effects`) and the result types every strategy
returns (`results`: `unreachable` says whether it is proven). A new strategy is one module with a function
`PlanRequest -> PlanResult`, named in `strategies.STRATEGIES`.
"""
