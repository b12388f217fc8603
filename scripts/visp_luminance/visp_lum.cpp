// Reference dump of ViSP vpFeatureLuminance (s, L) for a test image.
// Usage: visp_lum img.pgm out.txt
#include <cstdio>
#include <visp3/core/vpConfig.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/visual_features/vpFeatureLuminance.h>

// Subclass only to read protected members (border, per-pixel x,y) for checking.
struct Probe : public vpFeatureLuminance {
  unsigned int border() const { return bord; }
  const vpLuminance &info(unsigned int k) const { return pixInfo[k]; }
  unsigned int nr() const { return nbr; }
  unsigned int nc() const { return nbc; }
};

int main(int argc, char **argv) {
  vpImage<unsigned char> I;
  vpImageIo::read(I, argv[1]);
  const double px = 100, py = 110, u0 = 39.5, v0 = 29.5, Z = 0.7;
  vpCameraParameters cam(px, py, u0, v0);
  Probe f;
  f.init(I.getHeight(), I.getWidth(), Z);
  f.setCameraParameters(cam);
  f.buildFrom(I);
  vpColVector s = f.get_s();
  vpMatrix L = f.interaction();
  FILE *o = fopen(argv[2], "w");
  fprintf(o, "version %d.%d.%d\n", VISP_VERSION_MAJOR, VISP_VERSION_MINOR, VISP_VERSION_PATCH);
  fprintf(o, "size %u %u\n", I.getHeight(), I.getWidth());
  fprintf(o, "border %u\n", f.border());
  fprintf(o, "dim %u %u %u\n", s.getRows(), L.getRows(), L.getCols());
  // pixel (row,col) in ViSP loop order, reconstructed from border + loop; x,y from pixInfo
  unsigned int b = f.border(), k = 0;
  for (unsigned int i = b; i < f.nr() - b; i++)
    for (unsigned int j = b; j < f.nc() - b; j++, k++) {
      const vpLuminance &p = f.info(k);
      fprintf(o, "p %u %u %.17g %.17g %.17g %.17g %.17g %.17g", i, j, p.x, p.y, p.Ix, p.Iy, p.I, s[k]);
      for (unsigned int c = 0; c < 6; c++) fprintf(o, " %.17g", L[k][c]);
      fprintf(o, "\n");
    }
  fclose(o);
  return 0;
}
