"""The user's worlds: glTF assets as objects (`assets`), a .blend read as triangles and materials (`blendfile`,
`blenddata`), the `blend` layout on its geometry (`blendroom`, `worldgeometry`) and the demo kitchen
(`kitchen`). Each registers what it provides with the layers below (a layout, a shape builder, a world
check, a family); the scenes package imports them."""
