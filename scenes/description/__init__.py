"""The scene's description: the scene and its rig (`scene`), what a config asks for (`config`), the built-in
presets (`presets`) and the registry of object families (`families`)."""
