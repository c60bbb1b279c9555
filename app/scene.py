"""FrameResult -> named viser scene nodes: the cloud, the helmet, the gaze envelope, voxels, OOIs, ROIs, frontiers.

Node names never change; what is absent is hidden with `.visible` (viser keeps a removed node's messages for
clients that connect later). One display frame, the map's world: /world carries T_display_world (identity when
the camera pose is known; it stands the camera frame upright otherwise), /world/camera carries T_world_camera
and holds what the engine gives in the camera frame (cloud, frustum, head, gaze); the voxels, ROIs, OOI boxes
and frontiers hang directly under /world in world coordinates.
"""

from __future__ import annotations

import time

import numpy as np
import viser

from hpt4m_app.state.coloring import (ALERT_COLOR, SLICE_COLOR, blend_colors, heat_palette, layer_heat,
                                      person_tint)
from hpt4m_app.state.decimation import CloudSampler, T_to_wxyz_position, auto_decimation, gaze_cylinder_pose
from hpt4m_app.state.views import View
from hpt4m.ooi.instance_map import STATE_COLORS

N_INSTANCES = 24  # fixed pools of nodes, shown or hidden
N_ROIS = 8
N_FRONTIERS = 8
N_OTHERS = 15  # people drawn besides the primary (tracker.max_people is at most 16)
LAYERS = ("cloud", "heat", "slice", "helmet", "gaze", "frustum", "grid", "ooi", "rois", "frontiers", "truth")
LAYERS_OFF = ("frustum", "frontiers", "truth")  # clutter over the objects: off until asked for
HEAT_MIN = 0.05  # warm voxels drawn as heat points from this heat up (fainter ones are the cloud's colours only)
HEAT_FULL = 0.3  # heat points take the top of the palette from this heat (or the map's hottest voxel) up
HEAT_POINT = 2.5  # heat points are this many times the cloud's point size: attention shows at the default zoom
SLICE_POINT = 0.45  # voxels of the gradient slice at the slider's level: small dark dots over the heat points, so
# the heat round them stays readable (at the default 75% nearly every warm voxel is in the slice)
ALERT_MIN_SIZE = 0.35  # m: a flagged object's pulsing box is at least this big, so a small one is not missed
LABEL_STEP = 0.25  # m, extra height of a label per label below it in the image (keeps neighbours readable)


def drawn_heat(view: View, hidden=()) -> "np.ndarray | None":
    """(M,) the heat drawn at each of view.map_points: the team's (the map's), or with people hidden the highest of
    the shown people's layers (a voxel only hidden people heated is cold here). None: no map yet."""
    if view.map_heat is None:
        return None
    if view.map_layers is None or not any(int(h) in hidden for h in view.layer_ids):
        return np.asarray(view.map_heat, np.float32)
    return layer_heat(view.map_layers, view.layer_ids, hidden)


class SceneView:
    """Creates the scene's nodes once and updates them from one View per call (inside server.atomic())."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        s = server.scene
        s.set_up_direction("+z")
        self.grid = s.add_grid("/grid", width=12.0, height=12.0, cell_size=0.5, section_size=1.0, plane="xy")
        self.world = s.add_frame("/world", show_axes=False)
        self.camera = s.add_frame("/world/camera", show_axes=False)
        self.cloud = s.add_point_cloud("/world/camera/cloud", points=np.zeros((1, 3), np.float32),
                                       colors=np.zeros((1, 3), np.uint8), point_size=0.012,
                                       precision="float32", point_shape="square", point_shading="flat")
        self.frustum = s.add_camera_frustum("/world/camera/frustum", fov=1.0, aspect=4 / 3, scale=0.25,
                                            color=(40, 40, 40), thickness=0.01)
        self.head = s.add_frame("/world/camera/head", axes_length=0.25, axes_radius=0.012, visible=False)
        self.helmet = s.add_icosphere("/world/camera/head/helmet", radius=0.15, color=(255, 130, 20), opacity=0.55,
                                      position=(0.0, 0.0, 0.05))
        # sized each update from the envelope the engine used for that frame (View.envelope_*)
        self.gaze = s.add_cylinder("/world/camera/gaze", radius=0.25, height=4.0, color=(255, 200, 40),
                                   opacity=0.18, visible=False, cast_shadow=False, receive_shadow=False)
        self.truth_head = s.add_frame("/world/camera/truth_head", axes_length=0.18, axes_radius=0.005, visible=False)
        # the other tracked people (View.others): each a head frame with a sphere and a gaze in the person's colour
        self.other_heads, self.other_gazes, self.other_balls = [], [], []
        for k in range(N_OTHERS):
            self.other_heads.append(s.add_frame(f"/world/camera/people/{k}", axes_length=0.2, axes_radius=0.01,
                                                visible=False))
            self.other_balls.append(s.add_icosphere(f"/world/camera/people/{k}/head", radius=0.12,
                                                    color=(255, 255, 255), opacity=0.5, position=(0.0, 0.0, 0.05)))
            self.other_gazes.append(s.add_cylinder(f"/world/camera/people_gaze/{k}", radius=0.25, height=4.0,
                                                   color=(255, 255, 255), opacity=0.18, visible=False,
                                                   cast_shadow=False, receive_shadow=False))
        # the attention: warm voxels in the palette, larger than the cloud's points; the slice's voxels above them
        self.slice = s.add_point_cloud("/world/slice", points=np.zeros((1, 3), np.float32),
                                       colors=np.zeros((1, 3), np.uint8), point_size=0.012 * HEAT_POINT * SLICE_POINT,
                                       precision="float32",
                                       point_shape="circle", point_shading="flat", visible=False)
        self.voxels = s.add_point_cloud("/world/voxels", points=np.zeros((1, 3), np.float32),
                                        colors=np.zeros((1, 3), np.uint8), point_size=0.012 * HEAT_POINT,
                                        precision="float32",
                                        point_shape="circle", point_shading="flat", visible=False)
        self.inst_boxes, self.inst_labels = [], []
        for k in range(N_INSTANCES):
            self.inst_boxes.append(s.add_box(f"/world/ooi/{k}", color=STATE_COLORS["undiscovered"],
                                             dimensions=(0.1, 0.1, 0.1), wireframe=True, visible=False))
            self.inst_labels.append(s.add_label(f"/world/ooi/{k}/label", text="", position=(0.0, 0.0, 0.0),
                                                anchor="bottom-center", font_screen_scale=0.9, visible=False))
        # the subject left with these undiscovered: solid, pulsing boxes in the alert's own colour, with a label,
        # until the alert is acknowledged (whatever playback does meanwhile)
        self.alert_boxes = [s.add_box(f"/world/alert/{k}", color=ALERT_COLOR, dimensions=(0.1, 0.1, 0.1), opacity=0.5,
                                      cast_shadow=False, receive_shadow=False, visible=False)
                            for k in range(N_INSTANCES)]
        self.alert_labels = [s.add_label(f"/world/alert/{k}/label", text="", position=(0.0, 0.0, 0.0),
                                         anchor="bottom-center", font_screen_scale=1.1, visible=False)
                             for k in range(N_INSTANCES)]
        self.rois = [s.add_box(f"/world/roi/{k}", color=(255, 255, 255), dimensions=(0.1, 0.1, 0.1),
                               wireframe=True, visible=False) for k in range(N_ROIS)]
        # frontiers can span the whole room: wireframes, so they never veil the cloud or the gaze
        self.frontiers = [s.add_box(f"/world/frontier/{k}", color=(150, 150, 230), dimensions=(0.1, 0.1, 0.1),
                                    wireframe=True, visible=False, cast_shadow=False, receive_shadow=False)
                          for k in range(N_FRONTIERS)]
        self.sampler = CloudSampler()
        self.layers = {name: name not in LAYERS_OFF for name in LAYERS}
        # display choices for several people's heat (one scene for every page, as the layers): the voxels' colouring
        # (server.heat_color, set by the workbench before each update) and the people whose layer is not drawn
        self.heat_color = "heat"
        self.hidden_people: set[int] = set()
        self.voxels_shown = 0  # heat voxels drawn by the last map update
        self._intrinsics = None
        self._T_world_camera = None
        self._T_display_world = None
        self.points_shown = 0
        self._up = np.array([0.0, 0.0, 1.0])  # the world's up, for the alert labels between map updates

    # ------------------------------------------------------------ per update

    def update(self, view: View, *, color_mode: str, point_size: float, decimation: int, max_points: int,
               depth_range: tuple[float, float], geometry_hz: float,
               map_too: bool = True, flagged: tuple = ()) -> None:
        """One View into the nodes. map_too: also the slower things (voxels, ROIs, OOIs, frontiers); flagged: the
        open alert's (label, world position) pairs (Session.alert)."""
        frame = view.frame
        intr = frame.intrinsics
        L = self.layers
        if self._T_display_world is None or not np.allclose(self._T_display_world, view.T_display_world):
            self._T_display_world = view.T_display_world.copy()
            self.world.wxyz, self.world.position = T_to_wxyz_position(view.T_display_world)
        if self._T_world_camera is None or not np.allclose(self._T_world_camera, view.T_world_camera):
            self._T_world_camera = view.T_world_camera.copy()
            self.camera.wxyz, self.camera.position = T_to_wxyz_position(view.T_world_camera)
            T_display_camera = view.T_display_world @ view.T_world_camera
            ahead = T_display_camera[:3, 3] + 2.5 * T_display_camera[:3, 2]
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
        stale = False  # the cloud on screen is an older frame's geometry: the head stays with it
        if L["cloud"]:
            sample = self.sampler.sample(frame.depth, intr)
            stale = sample.stale
            rgb = frame.color.reshape(-1, 3)[sample.flat_idx]
            heat = None if view.pixel_heat is None else view.pixel_heat.reshape(-1)[sample.flat_idx]
            colors = blend_colors(rgb, heat, color_mode)
            if sample.points is not None:
                self.cloud.points = sample.points
            self.cloud.colors = colors
            self.points_shown = len(sample.flat_idx)
        if self.cloud.point_size != point_size:
            self.cloud.point_size = point_size
            self.voxels.point_size = HEAT_POINT * point_size
            self.slice.point_size = HEAT_POINT * SLICE_POINT * point_size

        # helmet and gaze envelope (camera frame, under /world/camera)
        pose = view.pose
        if pose is not None and not stale:  # a pose comes with an engine result, and the envelope it used
            self.head.wxyz, self.head.position = T_to_wxyz_position(pose.T_camera_head)
            if self.gaze.radius != view.envelope_diameter / 2.0:
                self.gaze.radius = view.envelope_diameter / 2.0
            length = max(view.gaze_length, 0.05)  # ends at the first surface it meets
            wxyz, pos = gaze_cylinder_pose(pose.T_camera_head, length)
            self.gaze.wxyz, self.gaze.position = wxyz, pos
            if self.gaze.height != length:
                self.gaze.height = length
        if not stale:  # else head, gaze and true head stay with the geometry on screen until it is resent
            self.head.visible = pose is not None and L["helmet"]
            self.gaze.visible = pose is not None and L["gaze"]
            truth = view.true_T_camera_head
            if truth is not None and L["truth"]:
                self.truth_head.wxyz, self.truth_head.position = T_to_wxyz_position(truth)
            self.truth_head.visible = truth is not None and L["truth"]
            self._update_others(view)
        if map_too:
            self.update_map(view, flagged)
        else:
            self._pulse(flagged)

    def _update_others(self, view: View) -> None:
        """The other tracked people's heads and gazes, from the node pool (hidden where unused)."""
        L = self.layers
        for k, (head, ball, gaze) in enumerate(zip(self.other_heads, self.other_balls, self.other_gazes)):
            person = view.others[k] if k < len(view.others) else None
            head.visible = person is not None and L["helmet"]
            gaze.visible = person is not None and L["gaze"]
            if person is None:
                continue
            head.wxyz, head.position = T_to_wxyz_position(person.T_camera_head)
            if ball.color != person.color:
                ball.color = gaze.color = person.color
            if gaze.radius != view.envelope_diameter / 2.0:
                gaze.radius = view.envelope_diameter / 2.0
            length = max(person.gaze_length, 0.05)
            gaze.wxyz, gaze.position = gaze_cylinder_pose(person.T_camera_head, length)
            if gaze.height != length:
                gaze.height = length

    def update_map(self, view: View, flagged: tuple = ()) -> None:
        """Voxels, OOI instances, ROIs, frontiers and the open alert: world frame, under /world, from fixed pools."""
        L = self.layers
        heat = drawn_heat(view, self.hidden_people)
        warm = None if heat is None else np.flatnonzero(heat >= HEAT_MIN)
        show_vox = L["heat"] and warm is not None and len(warm) > 0
        self.voxels.visible = show_vox
        self.voxels_shown = len(warm) if show_vox else 0
        if show_vox:
            self.voxels.points = np.asarray(view.map_points[warm], np.float32)
            # relative to the hottest voxel drawn (at least HEAT_FULL): the attended spot is red at a glance, early too
            level = heat[warm] / max(float(heat.max()), HEAT_FULL)
            if self.heat_color == "by person" and view.map_layers is not None:
                self.voxels.colors = person_tint(view.map_layers[warm], view.layer_ids, level, self.hidden_people)
            else:
                self.voxels.colors = heat_palette(level)
        slice_points = view.slice_points
        if slice_points is not None and view.slice_layers is not None and self.hidden_people:
            # the engine's slice (of the team's heat) where a shown person heated it: a hidden one's spot stays bare
            slice_points = slice_points[layer_heat(view.slice_layers, view.layer_ids, self.hidden_people) >= HEAT_MIN]
        show_slice = L["slice"] and slice_points is not None and len(slice_points) > 0
        self.slice.visible = show_slice
        if show_slice:
            self.slice.points = np.asarray(slice_points, np.float32)
            self.slice.colors = np.tile(np.array(SLICE_COLOR, np.uint8), (len(slice_points), 1))
        self._pulse(flagged, view.up_world)
        up = view.up_world
        intr = view.frame.intrinsics
        placed: list[tuple[float, float]] = []  # image (u, v) of the labels placed so far
        for k, (box, label) in enumerate(zip(self.inst_boxes, self.inst_labels)):
            inst = view.instances[k] if k < len(view.instances) and L["ooi"] else None
            if inst is None:
                box.visible = label.visible = False
                continue
            box.position = inst.center_world
            box.dimensions = tuple(float(x) for x in inst.size)
            box.color = STATE_COLORS.get(inst.state, (255, 255, 255))
            # labels that line up as the sensor sees them (the usual viewpoint) would print over each other:
            # each goes up one step per label already placed near it in the image
            below = 0
            if inst.box_px is not None:
                u, v = (inst.box_px[0] + inst.box_px[2]) / 2, (inst.box_px[1] + inst.box_px[3]) / 2
                below = sum(abs(u - pu) < 0.3 * intr.width and abs(v - pv) < 0.15 * intr.height for pu, pv in placed)
                placed.append((u, v))
            label.position = tuple(up * (float(inst.size.max()) / 2 + 0.04 + LABEL_STEP * below))
            label.text = inst.label
            box.visible = label.visible = True
        for k, node in enumerate(self.rois):
            roi = view.rois[k] if k < len(view.rois) and L["rois"] else None
            node.visible = roi is not None
            if roi is not None:
                node.position, node.dimensions = roi.center_world, tuple(float(x) for x in roi.size)
        for k, node in enumerate(self.frontiers):
            fr = view.frontiers[k] if k < len(view.frontiers) and L["frontiers"] else None
            node.visible = fr is not None
            if fr is not None:
                node.position, node.dimensions = fr[0], tuple(float(x) for x in fr[1])

    def _pulse(self, flagged: tuple, up=None) -> None:
        """The open alert's objects: boxes that pulse (at every update, so they move while paused too), labelled."""
        pulse = 1.0 + 0.25 * np.sin(time.monotonic() * 6.0)
        up = self._up if up is None else up
        self._up = up
        for k, (box, label) in enumerate(zip(self.alert_boxes, self.alert_labels)):
            shown = k < len(flagged)
            box.visible = label.visible = shown
            if shown:
                text, position = flagged[k]
                box.position = position
                box.dimensions = (ALERT_MIN_SIZE * pulse,) * 3
                label.position = tuple(float(x) for x in up * (ALERT_MIN_SIZE * 0.75 + 0.05))
                if label.text != f"LEFT UNDISCOVERED: {text}":
                    label.text = f"LEFT UNDISCOVERED: {text}"

    def invalidate(self) -> None:
        """Resend the cloud geometry next update (new source, seek)."""
        self.sampler.invalidate()
