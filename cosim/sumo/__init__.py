"""SUMO: the only libsumo/traci import (`bridge`), its vehicle commands, coordinates, the
per-world sync that alone composes and parses SUMO ids, network copies, traffic."""
