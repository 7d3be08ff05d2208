"""Image backends (Mitsuba, Blender) behind one interface, the camera (white balance, tone, sensor), the sample
writer, the dataset layout, and the subcommands that make and inspect datasets. Ground truth is groundtruth's."""
