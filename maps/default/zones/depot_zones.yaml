# safenav zones: Nav2 costmap filter masks (docs/maps.md "Zones")
filters:
  - {type: 0, base: 0.0, multiplier: 1.0, yaml_filename: keepout_mask.yaml}
  - {type: 2, base: 0.0, multiplier: 0.01, yaml_filename: speed_mask.yaml}
