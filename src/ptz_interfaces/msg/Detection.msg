# One detected object in one camera image.

int32 NO_ID = -1

int32 track_id               # per-camera track id, NO_ID when untracked
int32 truth_id               # simulator ground-truth target id; NO_ID on real detectors
string class_name            # "person", "vehicle", ...
float32 confidence           # detector score, 0..1

float32 cx                   # px, bounding-box centre in the image (origin top-left, x right, y down)
float32 cy                   # px
float32 width                # px
float32 height               # px
bool truncated               # box touches the image border

float32 x_offset             # (cx - W/2) / W, in [-0.5, 0.5]; paper eq. 2, normalised
float32 y_offset             # (cy - H/2) / H, in [-0.5, 0.5]
float32 area_ratio           # width*height / (W*H); paper eq. 3

float64 bearing              # rad, world yaw of the ray through the box centre
float64 elevation            # rad, elevation of that ray (negative = below horizon)
bool has_ground_position     # ground_position is valid (ray meets the ground plane)
geometry_msgs/Point ground_position  # m, world frame, where the ray meets z = 0

float32[] feature            # appearance feature (L2-normalised), empty if not computed
