#include "occ/synth/Geometry.hpp"

#include <algorithm>
#include <cmath>

namespace occ::synth {

double Primitive::FootprintRadius() const {
    switch (shape) {
        case Shape::kBox:
            return std::hypot(half.x(), half.y());
        case Shape::kCylinder:
            return half.x();
        case Shape::kEllipsoid:
            return std::max(half.x(), half.y());
    }
    return 0.0;
}

namespace {

std::optional<double> IntersectBox(const Primitive& p, const Ray& ray, double t_min, double t_max) {
    // Into the box frame (rotation about z by -yaw), then the slab test.
    const double c = std::cos(p.yaw);
    const double s = std::sin(p.yaw);
    const Eigen::Vector3d d = ray.origin - p.center;
    const Eigen::Vector3d o(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
    const Eigen::Vector3d u(c * ray.dir.x() + s * ray.dir.y(), -s * ray.dir.x() + c * ray.dir.y(),
                            ray.dir.z());
    double t0 = -INFINITY;
    double t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (std::abs(u[a]) < 1e-12) {
            if (std::abs(o[a]) > p.half[a]) return std::nullopt;
            continue;
        }
        double ta = (-p.half[a] - o[a]) / u[a];
        double tb = (p.half[a] - o[a]) / u[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return std::nullopt;
    }
    if (t0 > t_min && t0 < t_max) return t0;
    return std::nullopt;
}

std::optional<double> IntersectCylinder(const Primitive& p, const Ray& ray, double t_min,
                                        double t_max) {
    const double r = p.half.x();
    const double z0 = p.center.z() - p.half.z();
    const double z1 = p.center.z() + p.half.z();
    const double ox = ray.origin.x() - p.center.x();
    const double oy = ray.origin.y() - p.center.y();
    const double dx = ray.dir.x();
    const double dy = ray.dir.y();
    double best = t_max;
    bool hit = false;
    const double a = dx * dx + dy * dy;
    if (a > 1e-12) {
        const double b = ox * dx + oy * dy;
        const double cc = ox * ox + oy * oy - r * r;
        const double disc = b * b - a * cc;
        if (disc >= 0.0) {
            const double t = (-b - std::sqrt(disc)) / a;  // entering the side
            const double z = ray.origin.z() + t * ray.dir.z();
            if (t > t_min && t < best && z >= z0 && z <= z1) {
                best = t;
                hit = true;
            }
        }
    }
    // Caps: entering from above through the top, from below through the bottom.
    if (std::abs(ray.dir.z()) > 1e-12) {
        const double zc = ray.dir.z() < 0.0 ? z1 : z0;
        const double t = (zc - ray.origin.z()) / ray.dir.z();
        const double x = ox + t * dx;
        const double y = oy + t * dy;
        if (t > t_min && t < best && x * x + y * y <= r * r) {
            best = t;
            hit = true;
        }
    }
    return hit ? std::optional<double>(best) : std::nullopt;
}

std::optional<double> IntersectEllipsoid(const Primitive& p, const Ray& ray, double t_min,
                                         double t_max) {
    const Eigen::Vector3d o = (ray.origin - p.center).cwiseQuotient(p.half);
    const Eigen::Vector3d u = ray.dir.cwiseQuotient(p.half);
    const double a = u.squaredNorm();
    const double b = o.dot(u);
    const double c = o.squaredNorm() - 1.0;
    const double disc = b * b - a * c;
    if (disc < 0.0 || c < 0.0) return std::nullopt;  // missed, or the origin is inside
    const double t = (-b - std::sqrt(disc)) / a;
    if (t > t_min && t < t_max) return t;
    return std::nullopt;
}

}  // namespace

std::optional<double> Intersect(const Primitive& p, const Ray& ray, double t_min, double t_max) {
    switch (p.shape) {
        case Shape::kBox:
            return IntersectBox(p, ray, t_min, t_max);
        case Shape::kCylinder:
            return IntersectCylinder(p, ray, t_min, t_max);
        case Shape::kEllipsoid:
            return IntersectEllipsoid(p, ray, t_min, t_max);
    }
    return std::nullopt;
}

Eigen::Vector3d SurfaceNormal(const Primitive& p, const Eigen::Vector3d& x) {
    const Eigen::Vector3d d = x - p.center;
    switch (p.shape) {
        case Shape::kBox: {
            const double c = std::cos(p.yaw);
            const double s = std::sin(p.yaw);
            const Eigen::Vector3d q(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
            int axis = 0;
            (q.cwiseAbs().cwiseQuotient(p.half)).maxCoeff(&axis);
            Eigen::Vector3d n = Eigen::Vector3d::Zero();
            n[axis] = q[axis] < 0.0 ? -1.0 : 1.0;
            return {c * n.x() - s * n.y(), s * n.x() + c * n.y(), n.z()};
        }
        case Shape::kCylinder: {
            const double radial = std::hypot(d.x(), d.y()) / p.half.x();
            const double vertical = std::abs(d.z()) / p.half.z();
            if (vertical > radial && vertical > 0.999) return {0.0, 0.0, d.z() < 0.0 ? -1.0 : 1.0};
            const Eigen::Vector3d n(d.x(), d.y(), 0.0);
            return n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitX();
        }
        case Shape::kEllipsoid: {
            const Eigen::Vector3d n = d.cwiseQuotient(p.half.cwiseProduct(p.half));
            return n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
        }
    }
    return Eigen::Vector3d::UnitZ();
}

bool Contains(const Primitive& p, const Eigen::Vector3d& x, double margin) {
    const Eigen::Vector3d d = x - p.center;
    switch (p.shape) {
        case Shape::kBox: {
            const double c = std::cos(p.yaw);
            const double s = std::sin(p.yaw);
            const Eigen::Vector3d q(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
            return (q.cwiseAbs() - p.half).maxCoeff() <= margin;
        }
        case Shape::kCylinder:
            return std::hypot(d.x(), d.y()) <= p.half.x() + margin &&
                   std::abs(d.z()) <= p.half.z() + margin;
        case Shape::kEllipsoid:
            return d.cwiseQuotient(p.half + Eigen::Vector3d::Constant(margin)).squaredNorm() <= 1.0;
    }
    return false;
}

}  // namespace occ::synth
