"""FrameResult -> named viser scene nodes: the cloud, the helmet, the gaze envelope, OOIs, ROIs, frontiers.

Node names never change; what is absent is hidden with `.visible` (viser keeps a removed node's messages for
clients that connect later). All nodes but the grid hang under /camera, whose pose is T_world_camera, so
everything below is in the camera frame (OpenCV), as the engine gives it.
"""

from __future__ import annotations

import numpy as np
import viser

from hpt4m.display import (
    STATE_COLORS,
    CloudSampler,
    View,
    auto_decimation,
    blend_colors,
    gaze_cylinder_pose,
    T_to_wxyz_position,
)

N_INSTANCES = 24  # fixed pools of nodes, shown or hidden
N_ROIS = 8
N_FRONTIERS = 8
LAYERS = ("cloud", "helmet", "gaze", "frustum", "grid", "ooi", "rois", "frontiers", "truth")


class SceneView:
    """Creates the scene's nodes once and updates them from one View per call (inside server.atomic())."""

    def __init__(self, server: viser.ViserServer, *, envelope_length: float = 4.0) -> None:
        self.server = server
        self.envelope_length = envelope_length
        s = server.scene
        s.set_up_direction("+z")
        self.grid = s.add_grid("/grid", width=12.0, height=12.0, cell_size=0.5, section_size=1.0, plane="xy")
        self.camera = s.add_frame("/camera", show_axes=False)
        self.cloud = s.add_point_cloud("/camera/cloud", points=np.zeros((1, 3), np.float32),
                                       colors=np.zeros((1, 3), np.uint8), point_size=0.012,
                                       precision="float32", point_shape="square", point_shading="flat")
        self.frustum = s.add_camera_frustum("/camera/frustum", fov=1.0, aspect=4 / 3, scale=0.25,
                                            color=(40, 40, 40), thickness=0.01)
        self.head = s.add_frame("/camera/head", axes_length=0.25, axes_radius=0.012, visible=False)
        self.helmet = s.add_icosphere("/camera/head/helmet", radius=0.15, color=(255, 130, 20), opacity=0.55,
                                      position=(0.0, 0.0, 0.05))
        self.gaze = s.add_cylinder("/camera/gaze", radius=0.25, height=envelope_length, color=(255, 200, 40),
                                   opacity=0.18, visible=False, cast_shadow=False, receive_shadow=False)
        self.truth_head = s.add_frame("/camera/truth_head", axes_length=0.18, axes_radius=0.005, visible=False)
        self.inst_boxes, self.inst_labels = [], []
        for k in range(N_INSTANCES):
            self.inst_boxes.append(s.add_box(f"/camera/ooi/{k}", color=STATE_COLORS["undiscovered"],
                                             dimensions=(0.1, 0.1, 0.1), wireframe=True, visible=False))
            self.inst_labels.append(s.add_label(f"/camera/ooi/{k}/label", text="", position=(0.0, 0.0, 0.0),
                                                visible=False))
        self.rois = [s.add_box(f"/camera/roi/{k}", color=(255, 255, 255), dimensions=(0.1, 0.1, 0.1),
                               wireframe=True, visible=False) for k in range(N_ROIS)]
        self.frontiers = [s.add_box(f"/camera/frontier/{k}", color=(120, 120, 255), dimensions=(0.1, 0.1, 0.1),
                                    opacity=0.15, visible=False, cast_shadow=False, receive_shadow=False)
                          for k in range(N_FRONTIERS)]
        self.sampler = CloudSampler()
        self.layers = {name: True for name in LAYERS}
        self._intrinsics = None
        self._T_world_camera = None
        self.points_shown = 0

    # ------------------------------------------------------------ per update

    def update(self, view: View, *, color_mode: str, point_size: float, decimation: int, max_points: int,
               envelope_diameter: float, depth_range: tuple[float, float], geometry_hz: float) -> None:
        frame = view.frame
        intr = frame.intrinsics
        L = self.layers
        if self._T_world_camera is None or not np.allclose(self._T_world_camera, view.T_world_camera):
            self._T_world_camera = view.T_world_camera.copy()
            self.camera.wxyz, self.camera.position = T_to_wxyz_position(view.T_world_camera)
            ahead = view.T_world_camera[:3, 3] + 2.5 * view.T_world_camera[:3, 2]
            self.grid.position = (float(ahead[0]), float(ahead[1]), 0.0)  # the floor round what the camera sees
        if self._intrinsics != intr:
            self._intrinsics = intr
            self.frustum.fov = float(np.radians(intr.fov_deg[1]))
            self.frustum.aspect = intr.width / intr.height
        self.grid.visible = L["grid"]
        self.frustum.visible = L["frustum"]

        # cloud: geometry only when the depth moved, colours every time
        self.sampler.depth_min, self.sampler.depth_max = depth_range
        self.sampler.geometry_hz = geometry_hz
        self.sampler.set_step(decimation or auto_decimation(intr.width, intr.height, max_points))
        self.cloud.visible = L["cloud"]
        if L["cloud"]:
            sample = self.sampler.sample(frame.depth, intr)
            rgb = frame.color.reshape(-1, 3)[sample.flat_idx]
            heat = None if view.pixel_heat is None else view.pixel_heat.reshape(-1)[sample.flat_idx]
            colors = blend_colors(rgb, heat, color_mode)
            if sample.points is not None:
                self.cloud.points = sample.points
            self.cloud.colors = colors
            self.points_shown = len(sample.flat_idx)
        if self.cloud.point_size != point_size:
            self.cloud.point_size = point_size

        # helmet and gaze envelope
        pose = view.pose
        if pose is not None:
            self.head.wxyz, self.head.position = T_to_wxyz_position(pose.T_camera_head)
            wxyz, pos = gaze_cylinder_pose(pose.T_camera_head, self.envelope_length)
            self.gaze.wxyz, self.gaze.position = wxyz, pos
        self.head.visible = pose is not None and L["helmet"]
        self.gaze.visible = pose is not None and L["gaze"]
        r = envelope_diameter / 2.0
        if self.gaze.radius != r:
            self.gaze.radius = r
        if view.true_T_camera_head is not None and L["truth"]:
            self.truth_head.wxyz, self.truth_head.position = T_to_wxyz_position(view.true_T_camera_head)
            self.truth_head.visible = True
        else:
            self.truth_head.visible = False

        # OOI instances, ROIs, frontiers from fixed pools
        for k, (box, label) in enumerate(zip(self.inst_boxes, self.inst_labels)):
            inst = view.instances[k] if k < len(view.instances) and L["ooi"] else None
            if inst is None:
                box.visible = label.visible = False
                continue
            box.position = inst.center
            box.dimensions = tuple(float(x) for x in inst.size)
            box.color = STATE_COLORS.get(inst.state, (255, 255, 255))
            label.position = (0.0, -float(inst.size[1]) / 2 - 0.05, 0.0)  # above the box (camera y is down)
            label.text = inst.label
            box.visible = label.visible = True
        for k, node in enumerate(self.rois):
            roi = view.rois[k] if k < len(view.rois) and L["rois"] else None
            node.visible = roi is not None
            if roi is not None:
                node.position, node.dimensions = roi.center, tuple(float(x) for x in roi.size)
        for k, node in enumerate(self.frontiers):
            fr = view.frontiers[k] if k < len(view.frontiers) and L["frontiers"] else None
            node.visible = fr is not None
            if fr is not None:
                node.position, node.dimensions = fr[0], tuple(float(x) for x in fr[1])

    def invalidate(self) -> None:
        """Resend the cloud geometry next update (new source, seek)."""
        self.sampler.invalidate()
