# SPDX-License-Identifier: Apache-2.0
"""Synthetic road images: a textured ground plane rendered by its exact homography.

For tests and for measuring the estimator where the truth is known. The texture is a
multi-scale random pattern lying on the road plane y = h of the older image's road frame
(see plane_motion); each image is rendered at twice the resolution and area-downscaled,
so far road rows are not aliased. Everything above the road (the sky) is a flat grey.
"""
import cv2
import numpy as np

from safedrive_egomotion.plane_motion import rot_x, rot_y, rot_z

# KITTI 2011_09_26 P_rect_02 intrinsics and image size (shared/kitti/README.md).
KITTI_K = np.array([[721.5377, 0.0, 609.5593], [0.0, 721.5377, 172.854], [0.0, 0.0, 1.0]])
KITTI_SIZE = (1242, 375)
SKY_GREY = 180


def road_texture(seed=0, metres_per_texel=0.02, x_range_m=(-16.0, 16.0),
                 z_range_m=(1.0, 61.0), contrast=1.0):
    """(texture uint8, metres_per_texel, x0, z0): rows along z (forward), columns along x."""
    rng = np.random.default_rng(seed)
    rows = int((z_range_m[1] - z_range_m[0]) / metres_per_texel)
    cols = int((x_range_m[1] - x_range_m[0]) / metres_per_texel)
    texture = np.zeros((rows, cols), np.float32)
    for sigma, weight in ((1.5, 0.6), (4.0, 1.0), (12.0, 1.0)):
        noise = rng.standard_normal((rows, cols)).astype(np.float32)
        layer = cv2.GaussianBlur(noise, (0, 0), sigma)
        texture += weight * layer / layer.std()
    texture = 128 + contrast * 30 * texture
    return np.clip(texture, 0, 255).astype(np.uint8), metres_per_texel, x_range_m[0], \
        z_range_m[0]


def scaled_intrinsics(K, factor):
    """K of the same camera imaged at `factor` times the resolution (pixel centres kept)."""
    S = np.array([[factor, 0.0, 0.5 * factor - 0.5], [0.0, factor, 0.5 * factor - 0.5],
                  [0.0, 0.0, 1.0]])
    return S @ K


def render_road(texture, K=KITTI_K, size=KITTI_SIZE, height_m=1.65, pitch_rad=0.0,
                position_m=(0.0, 0.0), yaw_rad=0.0, roll_rad=0.0, supersample=2):
    """Image (H, W) uint8 of the textured road seen by the camera at `position_m`.

    position_m: (x right, z forward) of the camera in the road frame of the texture;
    yaw_rad: heading, positive turned left; pitch_rad: positive looking down.
    """
    pixels, metres, x0, z0 = texture
    Kh = scaled_intrinsics(np.asarray(K, float), supersample)
    width, height = size[0] * supersample, size[1] * supersample
    # Texture (column a, row b) -> road point (x0 + a m, h, z0 + b m) -> camera -> pixel.
    M = np.array([[metres, 0.0, x0], [0.0, 0.0, height_m], [0.0, metres, z0]])
    camera = np.array([position_m[0], 0.0, position_m[1]])
    # Road frame -> camera: Rx(pitch) Rz(roll) Ry(-yaw)^T (P - c); Ry(-yaw)^T = Ry(yaw).
    rotation = rot_x(pitch_rad) @ rot_z(roll_rad) @ rot_y(yaw_rad)
    G = Kh @ rotation @ (M - np.outer(camera, [0.0, 0.0, 1.0]))
    image = cv2.warpPerspective(pixels, G, (width, height), flags=cv2.INTER_LINEAR,
                                borderMode=cv2.BORDER_CONSTANT, borderValue=SKY_GREY)
    # Pixels whose ray does not reach the road ahead are sky (the warp would mirror the
    # plane behind the camera into them).
    # The ray's downward component in the road frame is linear in (u, v).
    cu, cv, c0 = np.linalg.inv(Kh).T @ rotation[:, 1]
    down = np.add.outer(cv * np.arange(height, dtype=np.float32) + c0,
                        cu * np.arange(width, dtype=np.float32))
    image[down < 1e-3] = SKY_GREY
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def road_pair(distance_m, yaw_rad=0.0, pitch_rad=0.0, pitch_change_rad=0.0, seed=0,
              noise_std=0.0, texture=None, **kwargs):
    """(older, newer) images of the road for a car that drives a chord `distance_m`.

    The camera moves along the chord of its arc, as plane_motion models it.
    """
    texture = texture if texture is not None else road_texture(seed)
    older = render_road(texture, pitch_rad=pitch_rad, **kwargs)
    position = (-distance_m * np.sin(yaw_rad / 2), distance_m * np.cos(yaw_rad / 2))
    newer = render_road(texture, pitch_rad=pitch_rad + pitch_change_rad, position_m=position,
                        yaw_rad=yaw_rad, **kwargs)
    if noise_std > 0:
        rng = np.random.default_rng(seed + 1)
        older, newer = (np.clip(image + rng.normal(0, noise_std, image.shape), 0, 255)
                        .astype(np.uint8) for image in (older, newer))
    return older, newer
