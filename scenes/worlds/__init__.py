"""The user's worlds: glTF assets as objects (`assets`), a .blend read as triangles and materials (`blendfile`,
`blenddata`), the `blend` layout on its geometry (`blendroom`, `worldgeometry`) and the demo kitchen
(`kitchen`). Loaded by name from below (clearstereo.registry) where a scene has them."""
