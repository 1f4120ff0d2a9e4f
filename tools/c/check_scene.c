/* Load an MJCF scene in the system (Debian) MuJoCo, print its sizes as JSON and run the
 * held-arm rollout used by tools/export_scenes.py:
 *   check_scene SCENE.xml STATE.txt STEPS KP KD OUT_QPOS.txt
 * STATE.txt: 1+nq+nv numbers (time, qpos, qvel) = robosuite's flattened state.
 * Per step: mj_step1; ctrl[0..6] = qfrc_bias[0..6] + KP*(q0-q) - KD*qd (arm dofs 0..6);
 * ctrl[7..8] = (0.02, -0.02); mj_step2.  Final qpos written with %.17g, followed by per body
 * mass, inertia[3], ipos[3], iquat[4] (so the caller can compare the compiled inertias bit for bit).
 * Build: gcc -O2 -o check_scene tools/c/check_scene.c -lmujoco -lm   (not part of the Rust build) */
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  if (argc != 7) {
    fprintf(stderr, "usage: %s scene.xml state.txt steps kp kd out.txt\n", argv[0]);
    return 2;
  }
  char err[1000] = "";
  mjModel* m = mj_loadXML(argv[1], NULL, err, sizeof(err));
  if (!m) {
    fprintf(stderr, "load error: %s\n", err);
    return 1;
  }
  int steps = atoi(argv[3]);
  double kp = atof(argv[4]), kd = atof(argv[5]);
  mjData* d = mj_makeData(m);
  FILE* f = fopen(argv[2], "r");
  if (!f) { fprintf(stderr, "cannot open state\n"); return 1; }
  int n = 1 + m->nq + m->nv;
  double* s = (double*)malloc(sizeof(double) * n);
  for (int i = 0; i < n; i++) {
    if (fscanf(f, "%lf", &s[i]) != 1) { fprintf(stderr, "short state file\n"); return 1; }
  }
  fclose(f);
  d->time = s[0];
  for (int i = 0; i < m->nq; i++) d->qpos[i] = s[1 + i];
  for (int i = 0; i < m->nv; i++) d->qvel[i] = s[1 + m->nq + i];
  mj_forward(m, d);
  double q0[7];
  for (int i = 0; i < 7; i++) q0[i] = d->qpos[i];
  double ncon = 0;
  for (int t = 0; t < steps; t++) {
    mj_step1(m, d);
    for (int i = 0; i < 7; i++)
      d->ctrl[i] = d->qfrc_bias[i] + kp * (q0[i] - d->qpos[i]) - kd * d->qvel[i];
    d->ctrl[7] = 0.02;
    d->ctrl[8] = -0.02;
    mj_step2(m, d);
    ncon += d->ncon;
  }
  FILE* o = fopen(argv[6], "w");
  for (int i = 0; i < m->nq; i++) fprintf(o, "%.17g\n", d->qpos[i]);
  /* then per body: mass, inertia[3], ipos[3], iquat[4] */
  for (int b = 0; b < m->nbody; b++) {
    fprintf(o, "%.17g\n", m->body_mass[b]);
    for (int k = 0; k < 3; k++) fprintf(o, "%.17g\n", m->body_inertia[3 * b + k]);
    for (int k = 0; k < 3; k++) fprintf(o, "%.17g\n", m->body_ipos[3 * b + k]);
    for (int k = 0; k < 4; k++) fprintf(o, "%.17g\n", m->body_iquat[4 * b + k]);
  }
  fclose(o);
  printf("{\"version\": \"%s\", \"nq\": %d, \"nv\": %d, \"nu\": %d, \"na\": %d, \"nbody\": %d, \"njnt\": %d, "
         "\"ngeom\": %d, \"nsite\": %d, \"nmesh\": %d, \"mean_ncon\": %g}\n",
         mj_versionString(), m->nq, m->nv, m->nu, m->na, m->nbody, m->njnt, m->ngeom, m->nsite, m->nmesh,
         ncon / (steps > 0 ? steps : 1));
  free(s);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
