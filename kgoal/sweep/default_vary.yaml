# What differs between the variants of `kgoal sweep` unless `--vary FILE` says otherwise.
# Every range is [low, high], drawn uniformly; a file of your own may leave out any block
# (it then keeps this default) or set it to null (nothing of that kind is varied).
placement:
  entities: movable      # every kg:Object standing on a kg:Furniture, or a list of entity names
  margin: 0.05           # metres kept free from each edge of the support's top
  spacing: 0.04          # metres kept free between the footprints of two entities
  base_clearance: 0.20   # metres kept free around the robot's base
  reach_share: 0.8       # within this share of the robot's kg:reach, where the support allows
  yaw: [-180, 180]       # degrees about the vertical
contents:
  level_share: [0.0, 0.9]    # contentLevel as a share of the container's contentVolume
  open_probability:          # chance that a container of the concept starts open
    kg:Carton: 0.5
    kg:Bottle: 0.5
  keep_goal_reachable: false # redraw a variant until the planner finds a plan
volumes:                 # contentVolume in litres, per concept (subconcepts included)
  kg:Cup: [0.2, 0.35]
  kg:Mug: [0.25, 0.4]
  kg:Bowl: [0.35, 0.6]
  kg:Carton: [0.8, 1.2]
physics:
  friction: [0.6, 1.0]   # the lateral friction coefficient of every movable entity
  mass_factor: [0.8, 1.25]
