/* The camera model, host and device: a pinhole whose image plane spans [-1, 1]^2 in units of the
 * scene info's cam_right and cam_up (their lengths carry the field of view and the aspect). */
#ifndef VRC_SHARED_CAMERA_H
#define VRC_SHARED_CAMERA_H
#include "shared/common.h"

/* Image-plane coordinates (sx, sy) of the point (u1, u2) in [0, 1)^2 of pixel (px, py) of a
 * width x height image; row 0 is the top of the image. The ray's direction is
 * normalize(cam_forward + sx cam_right + sy cam_up). */
VRC_FN void vrc_camera_plane(int px, int py, int width, int height, float u1, float u2, float* sx, float* sy) {
  *sx = 2.0f * ((float)px + u1) / (float)width - 1.0f;
  *sy = 1.0f - 2.0f * ((float)py + u2) / (float)height;
}

/* The angle one pixel spans at the image centre, in radians: the image plane spans 2 |cam_right|
 * over `width` pixels at unit distance (screen-space radius limits, the debug views). */
VRC_FN float vrc_pixel_angle(float right_length, int width) { return 2.0f * right_length / (float)width; }

#endif
