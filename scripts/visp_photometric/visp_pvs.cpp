// The reference library's photometric visual servoing example, run from given starts.
//
// Reproduces the loop of ViSP's example photometricVisualServoing (free-flying camera
// vpSimulatorCamera at 0.04 s, texture on a 0.6 x 0.43 m plane through vpImageSimulator with
// bilinear interpolation, 320x240 camera px = py = 870, u0 = 160, v0 = 120, vpFeatureLuminance
// with Z = 1, L at the goal cdMo = (0, 0, 1), Levenberg-Marquardt mu = 0.01 then 1e-4 once the
// counter passes 90, gain 30, stop when the sum of squared grey-level errors <= 1e4 or after
// niter iterations) without its display, and prints what each iteration saw and sent.
//
// Usage: visp_pvs texture.pgm starts.txt out.txt niter stop
//   stop: the sum of squared errors that ends a run (the example's: 10000; 0: run niter)
//   starts.txt: one start a line, "tx ty tz tux tuy tuz": cMo translation [m] and theta-u [deg]
// Output lines:
//   run K
//   it N cost tx ty tz tux tuy tuz vx vy vz wx wy wz scale   (cMo of the image; v sent; the
//                                                           robot's saturation factor)
//   end K iterations cost tx ty tz tux tuy tuz               (cMo after the last step)
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpMath.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/robot/vpImageSimulator.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureLuminance.h>

static void pose(FILE *o, const vpHomogeneousMatrix &M) {
  vpTranslationVector t = M.getTranslationVector();
  vpThetaUVector tu = M.getThetaUVector();
  fprintf(o, " %.9g %.9g %.9g %.9g %.9g %.9g", t[0], t[1], t[2], tu[0], tu[1], tu[2]);
}

int main(int argc, char **argv) {
  if (argc != 6) {
    fprintf(stderr, "usage: visp_pvs texture.pgm starts.txt out.txt niter stop\n");
    return 2;
  }
  vpImage<unsigned char> Itexture;
  vpImageIo::read(Itexture, argv[1]);
  const int niter = atoi(argv[4]);
  const double stop = atof(argv[5]);
  vpColVector X[4];
  const double corners[4][2] = {{-0.3, -0.215}, {0.3, -0.215}, {0.3, 0.215}, {-0.3, 0.215}};
  for (int i = 0; i < 4; i++) {
    X[i].resize(3);
    X[i][0] = corners[i][0];
    X[i][1] = corners[i][1];
    X[i][2] = 0;
  }
  vpCameraParameters cam(870, 870, 160, 120);
  std::ifstream starts(argv[2]);
  FILE *o = fopen(argv[3], "w");
  fprintf(o, "version %d.%d.%d\n", VISP_VERSION_MAJOR, VISP_VERSION_MINOR, VISP_VERSION_PATCH);
  double s0[6];
  int run = 0;
  while (starts >> s0[0] >> s0[1] >> s0[2] >> s0[3] >> s0[4] >> s0[5]) {
    vpImageSimulator sim;
    sim.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
    sim.init(Itexture, X);
    vpImage<unsigned char> I(240, 320, 0), Id;
    vpHomogeneousMatrix cdMo;
    cdMo[2][3] = 1;
    sim.setCameraPosition(cdMo);
    sim.getImage(I, cam);
    Id = I;
    vpHomogeneousMatrix cMo;
    cMo.buildFrom(s0[0], s0[1], s0[2], vpMath::rad(s0[3]), vpMath::rad(s0[4]), vpMath::rad(s0[5]));
    vpHomogeneousMatrix wMo, wMc;
    sim.setCameraPosition(cMo);
    I = 0;
    sim.getImage(I, cam);
    vpSimulatorCamera robot;
    robot.setSamplingTime(0.04);
    wMc = wMo * cMo.inverse();
    robot.setPosition(wMc);
    vpFeatureLuminance sI, sId;
    sI.init(I.getHeight(), I.getWidth(), 1.0);
    sI.setCameraParameters(cam);
    sI.buildFrom(I);
    sId.init(I.getHeight(), I.getWidth(), 1.0);
    sId.setCameraParameters(cam);
    sId.buildFrom(Id);
    vpMatrix Lsd, H;
    sId.interaction(Lsd);
    vpMatrix Hsd = Lsd.AtA();
    vpMatrix diagHsd(6, 6);
    diagHsd.eye(6);
    for (unsigned int i = 0; i < 6; i++) diagHsd[i][i] = Hsd[i][i];
    vpColVector v_max(6), error, v;
    for (unsigned int i = 0; i < 3; i++) v_max[i] = robot.getMaxTranslationVelocity();
    for (unsigned int i = 3; i < 6; i++) v_max[i] = robot.getMaxRotationVelocity();
    double mu = 0.01, lambda = 30, cost = 0;
    int iter = 1, n = 0;
    robot.setRobotState(vpRobot::STATE_VELOCITY_CONTROL);
    fprintf(o, "run %d\n", run);
    do {
      iter++;
      n++;
      sim.setCameraPosition(cMo);
      sim.getImage(I, cam);
      sI.buildFrom(I);
      sI.error(sId, error);
      cost = error.sumSquare();
      if (iter > 90) mu = 0.0001;
      H = ((mu * diagHsd) + Hsd).inverseByLU();
      v = -lambda * (H * Lsd.t() * error);
      vpColVector v_sat = vpRobot::saturateVelocities(v, v_max, false);
      fprintf(o, "it %d %.9g", n, cost);
      pose(o, cMo);
      for (unsigned int i = 0; i < 6; i++) fprintf(o, " %.9g", v[i]);
      fprintf(o, " %.9g\n", std::fabs(v[0]) > 0 ? v_sat[0] / v[0] : 1.0);
      robot.setVelocity(vpRobot::CAMERA_FRAME, v);
      wMc = robot.getPosition();
      cMo = wMc.inverse() * wMo;
    } while (cost > stop && iter < niter);
    fprintf(o, "end %d %d %.9g", run, n, cost);
    pose(o, cMo);
    fprintf(o, "\n");
    run++;
  }
  fclose(o);
  return 0;
}
