/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package: what a solid surface tells fix sph/slip about one of
   its boundary particles. Plane walls implement it inside fix sph/slip;
   a moving body (fix rigid/ellipse) implements it for its own particles.
   The slip fix asks only this interface: no branch per shape.
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_SURFACE_H
#define LMP_SPH_SLIP_SURFACE_H

namespace LAMMPS_NS {

class SPHSurface {
 public:
  virtual ~SPHSurface() = default;

  // geometry of boundary particle i at position x:
  //   n      outward unit normal at the nearest surface point (solid -> fluid)
  //   xg     nearest surface point G
  //   depth  distance of x below the interface plane through G (>= 0 inside)
  //   vg, ag velocity and acceleration of the solid at G
  // all 3-vectors (z = 0 in 2D)
  virtual void surface_point(int i, const double *x, double *n, double *xg, double &depth,
                             double *vg, double *ag) = 0;

  // rigid motion beyond the velocity at G, for the traction form of the
  // Navier condition (fix sph/slip navier traction): the solid's angular
  // velocity about z (2D), so that its velocity at x is
  // v_G + omega z x (x - G), and the curvature of the surface at G of
  // particle i, positive where the solid is convex towards the fluid
  virtual double spin() const { return 0.0; }
  virtual double curvature(int /*i*/) const { return 0.0; }
};

}    // namespace LAMMPS_NS

#endif
