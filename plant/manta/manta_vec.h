/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_vec.h - internal: small 3-vector helpers (static inline, no state). */
#ifndef MANTA_VEC_H
#define MANTA_VEC_H

#include <math.h>

static inline void v3_set(double r[3], double x, double y, double z)
{
	r[0] = x, r[1] = y, r[2] = z;
}

static inline double v3_dot(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void v3_cross(const double a[3], const double b[3], double r[3])
{
	double x = a[1] * b[2] - a[2] * b[1];
	double y = a[2] * b[0] - a[0] * b[2];
	double z = a[0] * b[1] - a[1] * b[0];
	r[0] = x, r[1] = y, r[2] = z;
}

static inline double v3_norm(const double a[3])
{
	return sqrt(v3_dot(a, a));
}

/* r = a + k b */
static inline void v3_axpy(const double a[3], double k, const double b[3], double r[3])
{
	r[0] = a[0] + k * b[0], r[1] = a[1] + k * b[1], r[2] = a[2] + k * b[2];
}

static inline void v3_unit(const double a[3], double r[3])
{
	double n = v3_norm(a);
	double k = n > 0 ? 1.0 / n : 0.0;
	r[0] = a[0] * k, r[1] = a[1] * k, r[2] = a[2] * k;
}

/* Rotate about +z by (c, s) = (cos, sin) of the angle. */
static inline void v3_rotz(double c, double s, const double a[3], double r[3])
{
	double x = c * a[0] - s * a[1], y = s * a[0] + c * a[1];
	r[0] = x, r[1] = y, r[2] = a[2];
}

/* Rotation matrix (row-major) of a unit quaternion q = (w, x, y, z), body to world. */
static inline void quat_to_dcm(const double q[4], double r[9])
{
	double w = q[0], x = q[1], y = q[2], z = q[3];
	r[0] = 1 - 2 * (y * y + z * z), r[1] = 2 * (x * y - w * z), r[2] = 2 * (x * z + w * y);
	r[3] = 2 * (x * y + w * z), r[4] = 1 - 2 * (x * x + z * z), r[5] = 2 * (y * z - w * x);
	r[6] = 2 * (x * z - w * y), r[7] = 2 * (y * z + w * x), r[8] = 1 - 2 * (x * x + y * y);
}

/* r = R a, r = R^T a */
static inline void m3_mul(const double m[9], const double a[3], double r[3])
{
	double x = m[0] * a[0] + m[1] * a[1] + m[2] * a[2];
	double y = m[3] * a[0] + m[4] * a[1] + m[5] * a[2];
	double z = m[6] * a[0] + m[7] * a[1] + m[8] * a[2];
	r[0] = x, r[1] = y, r[2] = z;
}

static inline void m3_tmul(const double m[9], const double a[3], double r[3])
{
	double x = m[0] * a[0] + m[3] * a[1] + m[6] * a[2];
	double y = m[1] * a[0] + m[4] * a[1] + m[7] * a[2];
	double z = m[2] * a[0] + m[5] * a[1] + m[8] * a[2];
	r[0] = x, r[1] = y, r[2] = z;
}

#endif
