"""The renderer: image backends (Mitsuba, Blender) behind one interface, and the camera (white balance, tone,
sensor). Ground truth is groundtruth's; the dataset pipeline that writes both is dataset's.

This package is the catalog of its backends: importing any part of it imports their modules, which register
their classes (render.backends.BACKENDS); neither loads its renderer (Mitsuba, bpy) until a backend is built.
"""

from clearstereo.render.backends import blender, mitsuba

del blender, mitsuba
