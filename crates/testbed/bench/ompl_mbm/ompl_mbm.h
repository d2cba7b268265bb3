/* C ABI of the ompl-mbm staticlib (src/lib.rs): the project's MotionBenchMaker
 * problems, its exact state check and its RRT-Connect, for OMPL in the same process.
 * Every call returns an error value instead of unwinding; mbm_last_error() says why. */
#ifndef OMPL_MBM_H
#define OMPL_MBM_H
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct MbmScene MbmScene; /* opaque: the Rust side's Scene */

typedef struct {
  int solved;           /* 1 when a path was found within the timeout */
  double plan_us;       /* the solve call only */
  size_t waypoints;     /* of the raw path */
  uint64_t states;      /* states the clearance checker evaluated */
  int64_t fine_failures;/* segments failing the fine check, -1 when not checked */
} MbmOursResult;

const char *mbm_last_error(void);
MbmScene *mbm_open(const char *path);
void mbm_close(MbmScene *s);
const char *mbm_scene_name(const MbmScene *s);
int mbm_counts(const MbmScene *s, size_t *total, size_t *marked_invalid, size_t *valid);
size_t mbm_dof(const MbmScene *s);
int mbm_limits(const MbmScene *s, double *lower, double *upper);
size_t mbm_index(const MbmScene *s, size_t i);
int mbm_start(const MbmScene *s, size_t i, double *q);
size_t mbm_num_valid_goals(const MbmScene *s, size_t i);
int mbm_valid_goal(const MbmScene *s, size_t i, size_t g, double *q);
int mbm_reach(const MbmScene *s, size_t i, double *r);
double mbm_resolution(double *padding);
int mbm_is_valid(const MbmScene *s, size_t i, const double *q);
int mbm_plan_ours(MbmScene *s, size_t i, uint64_t seed, double timeout_s, int check,
                  MbmOursResult *out);
/* Our planner with OMPL's DiscreteMotionValidator scheme over the same ArmChecker. */
int mbm_plan_ours_ompl_order(MbmScene *s, size_t i, uint64_t seed, double timeout_s, int check,
                             MbmOursResult *out);
int64_t mbm_fine_check(const MbmScene *s, size_t i, const double *path, size_t n);

#ifdef __cplusplus
}
#endif
#endif
