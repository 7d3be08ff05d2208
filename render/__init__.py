"""The renderer: image backends (Mitsuba, Blender) behind one interface, and the camera (white balance, tone,
sensor). Ground truth is groundtruth's; the dataset pipeline that writes both is dataset's."""
