#!/usr/bin/env python3
"""Export robosuite 1.4.1's full uncompiled scene XML (env.model.get_xml(), visual geoms included)
for the four tasks, with portable asset paths `/robosuite/models/assets/<rel>`.

dgn-rs writes these (with each episode's randomised values) as the `model_file` of the demos it
records, so robomimic and robosuite can reload our episodes with their own assets; dgn-rs itself
loads them by remapping the paths onto assets/ and dropping the visual geoms it does not ship.

Usage: /work/venv-rs/bin/python tools/export_full_scenes.py   (writes assets/scenes/<task>_full.xml)
"""
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "assets", "scenes")
TASKS = {"lift": "Lift", "can": "PickPlaceCan", "square": "NutAssemblySquare", "tool_hang": "ToolHang"}
HEADER = (
    "<!-- robosuite 1.4.1's full uncompiled MJCF (env.model.get_xml()) for Panda + OSC_POSE, exported by\n"
    "     tools/export_full_scenes.py. Asset paths are written /robosuite/models/assets/<rel>: robosuite's\n"
    "     edit_model_xml and dgn-rs's loader both remap them. dgn-rs stores it as demos' model_file.\n"
    "     robosuite (c) Stanford/UT-Austin et al., MIT licence: see assets/LICENSE-robosuite. -->\n"
)


def main():
    import mujoco
    import robosuite
    import robosuite as suite
    from robosuite import load_controller_config

    assert robosuite.__version__ == "1.4.1", robosuite.__version__
    assert mujoco.__version__ == "2.3.2", mujoco.__version__
    for short, name in TASKS.items():
        np.random.seed(0)
        env = suite.make(name, robots="Panda", controller_configs=load_controller_config(default_controller="OSC_POSE"),
                         has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                         reward_shaping=False, control_freq=20)
        xml = env.model.get_xml()
        xml = re.sub(r'file="[^"]*?/robosuite/models/assets/', 'file="/robosuite/models/assets/', xml)
        assert "/work/" not in xml, "an absolute path survived"
        xml = re.sub(r"^<\?xml[^>]*>\s*", "", xml)
        with open(os.path.join(OUT, f"{short}_full.xml"), "w") as f:
            f.write(HEADER + xml)
        print(short, len(xml))
        env.close()


if __name__ == "__main__":
    sys.exit(main())
