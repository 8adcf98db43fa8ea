"""Loading and checking an arm: model files and their checks, `package://` paths, the base-to-tool
chain, the force/torque sensor weld and procedural serial arms."""
