"""The built-in presets: scene settings by name, and the render settings each brings to a backend."""

from __future__ import annotations

import copy

# The exposure factor at which the room camera's sensor is at its base gain: about the metered exposure of a
# sunlit room (bench/picture_stats.py: the 10th percentile of the rooms' metered exposures, 0.013).
ROOM_BASE_EXPOSURE = 0.013

# Camera profiles (SensorConfig fields) that `camera.sensor.profiles` names. Noise in units of white: a shot
# variance of 1e-4 is 10,000 electrons at white, a read noise of 4e-4 is 4 electrons there. Both are colour
# cameras: a Bayer mosaic, demosaiced as Malvar, He and Cutler do, at base gain at the room's base exposure.
_COLOUR_CAMERA = {"cfa": "rggb", "demosaic": "malvar", "base_exposure": ROOM_BASE_EXPOSURE}
SENSOR_PROFILES: dict[str, dict] = {
    # a machine-vision or DSLR camera on a tripod at base gain (Booster's and Middlebury's way: a longer exposure,
    # never more gain): 5,000-20,000 electrons at white, 2-6 read, a raw converter's default chroma smoothing
    # (the blue channel's gain under warm light would otherwise show as blue speckle), lossless; a fraction of a
    # pixel of lens blur, as at a dataset's size (downsampled from the sensor: 0.3-0.6 px steepened the rooms'
    # spectrum slope beyond every photograph's, bench/picture_stats.py)
    "tripod": {
        **_COLOUR_CAMERA,
        "shot": [0.00005, 0.0002],
        "read": [0.0002, 0.0006],
        "blur_px": [0.0, 0.35],
        "vignetting": [0.05, 0.2],
        "max_gain": 1.0,
        "chroma_denoise_px": [0.8, 1.5],
    },
    # a phone in dim light: small photosites (1,250-5,000 electrons at white), the gain following the exposure to
    # 16x, its processor's stronger chroma smoothing and a JPEG
    "phone_dim": {
        **_COLOUR_CAMERA,
        "shot": [0.0002, 0.0008],
        "read": [0.0005, 0.0015],
        "blur_px": [0.5, 0.9],
        "vignetting": [0.2, 0.4],
        "max_gain": 16.0,
        "chroma_denoise_px": [1.0, 2.0],
        "jpeg_quality": [75, 92],
    },
}

PRESETS: dict[str, dict] = {
    "tabletop": {"layout": "tabletop", "width": 480, "height": 270},
    "flying": {
        "layout": "flying",
        "width": 480,
        "height": 270,
        "camera": {"baseline": [0.1, 0.35], "hfov_deg": [40.0, 70.0]},
        "objects": {
            "count": [6, 14],
            "scale": [3.0, 9.0],
            "families": {"glassware": 2.0, "primitive": 3.0, "pane": 0.8, "mirror": 0.8, "mesh": 0.0},
        },
    },
    "room": {
        "layout": "room",
        "width": 480,
        "height": 270,
        "camera": {
            "rig": "table_side",
            "distance": [0.3, 1.2],
            "elevation_deg": [8.0, 50.0],  # the far rig's
            "azimuth_deg": [-50.0, 50.0],
            "hfov_deg": [55.0, 75.0],
            "exposure": "metered",  # as a camera meters a room: mid-grey, then -1.5..+0.5 EV
            "meter": "scene",  # lighting set-ups keep set-up 0's exposure: a dimmer one looks dimmer
            "white_balance": "grey_world",
            "tone": "filmic",
            # a camera on a tripod at base gain, as real stereo datasets were shot (SENSOR_PROFILES)
            "sensor": {"enabled": True, "profiles": {"tripod": 1.0}},
        },
        "objects": {
            "count": [12, 22],
            "glass_count": [3, 6],
            "families": {
                # glass and clear plastic: 3.0 of the weight, as before the shaped families (the same glass share)
                "container": 0.9,
                "glassware": 0.45,
                "shaped_glass": 1.1,  # square, faceted, fluted, dimpled, handled, stoppered (scenes.samplers.shaped)
                "solid_glass": 0.2,
                "clear_plastic": 0.35,
                "mug": 1.0,
                "kitchenware": 0.5,
                "cutlery": 0.8,
                "tableware": 0.8,
                "book": 0.6,
                "carton": 0.6,
                "can": 0.5,
                "fruit": 1.0,
                "plant": 0.3,
                "towel": 0.4,
            },
            "occluder_prob": 0.35,
            "glass_door_prob": 0.5,
            "layered_prob": 0.15,
        },
        "materials": {
            "texel_width": "auto",  # (1280 before clearstereo 0.3, whatever the render width)
            "marks_prob": 0.5,  # fingerprints, dust, water spots, etching on half the glass
            "clutter": {
                "matte_textured": 1.0,
                "glossy_plastic": 1.0,
                "cardboard": 1.0,
                "fabric": 0.5,
                "ceramic": 1.0,
                "brushed_metal": 0.5,
                "frosted_plastic": 0.3,
            },
            "vessel": {
                "clear_glass": 3.0,
                "tinted_glass": 1.0,
                "crystal": 0.5,
                "frosted_glass": 0.5,
                "pet_plastic": 0.5,
                "frosted_plastic": 0.3,
                "coloured_glass": 0.4,  # green, amber, blue: darker where thicker
                "pressed_glass": 0.3,
            },
            "solid": {"clear_glass": 3.0, "crystal": 1.0, "tinted_glass": 0.5, "acrylic": 0.5, "coloured_glass": 0.3},
            "liquid": {"water": 3.0, "juice": 1.0, "oil": 0.5, "wine": 1.0, "milk": 1.0, "cloudy_water": 0.4, "milky_liquid": 0.4},
            "kitchenware": {"stainless": 2.0, "brushed_steel": 1.0, "scratched_metal": 1.0, "hammered_metal": 0.7},
            "window": {"window_glass": 2.0, "smudged_glass": 1.0},
        },
        "lights": {
            "area_lights": [1, 2],
            "area_radiance": [4.0, 10.0],
            "environment_intensity": [0.6, 1.5],
            "lamps": [0, 2],
            "temperature_k": [2700.0, 6500.0],
            "sun": 0.6,
            "key": 0.85,  # most rooms: a lamp or spot from the side, 3-8x the fill
            "lamp_radius": [0.02, 0.06],  # bulbs and spots with a size: shadows with a penumbra
            "key_radius": [0.02, 0.12],
        },
    },
    "tiny": {
        "layout": "tiny",
        "width": 64,
        "height": 48,
        "camera": {"baseline": [0.08, 0.12], "hfov_deg": [55.0, 65.0]},
        "objects": {"count": [1, 3], "scale": [3.0, 5.0]},
        "lights": {"area_lights": [1, 1]},
    },
}


# A user's .blend as the room: our glass and everyday things on its supports, the room's camera and framing.
PRESETS["blend"] = {
    "layout": "blend",
    "width": 480,
    "height": 270,
    "camera": {k: v for k, v in PRESETS["room"]["camera"].items() if k not in ("elevation_deg", "azimuth_deg")},
    "objects": {**copy.deepcopy(PRESETS["room"]["objects"]), "count": [8, 16], "occluder_prob": 0.0, "glass_door_prob": 0.0},
    "materials": copy.deepcopy(PRESETS["room"]["materials"]),
}


def preset(name: str) -> dict:
    if name not in PRESETS:
        raise KeyError(name)
    return copy.deepcopy(PRESETS[name])
