"""The seeded samplers that fill a scene: objects and vessels, everyday things, placement, the layouts (tabletop,
flying, tiny, room), lights, further illuminations, the builder and the config's validation."""
