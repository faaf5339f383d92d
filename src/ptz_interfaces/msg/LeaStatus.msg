# What one Local Executor Agent is doing with its current task.

uint8 STATE_IDLE = 0         # no task
uint8 STATE_SLEWING = 1      # target out of view: turning to the assignment's bearing
uint8 STATE_SEARCHING = 2    # at the bearing, looking for the target by appearance and position
uint8 STATE_ENHANCING = 3    # target found: acting to raise its confidence
uint8 STATE_DONE = 4         # confidence reached success_threshold (0.9, the paper's VERA threshold)
uint8 STATE_LOST = 5         # the target was in view and is gone
uint8 STATE_FAILED = 6       # step budget spent without reaching success_threshold

uint8 ACTION_STAY = 0        # LEA action types (paper section 3.2)
uint8 ACTION_UP = 1
uint8 ACTION_DOWN = 2
uint8 ACTION_LEFT = 3
uint8 ACTION_RIGHT = 4
uint8 ACTION_ZOOM_IN = 5
uint8 ACTION_ZOOM_OUT = 6

std_msgs/Header header
string camera_id
uint8 state
int32 global_target_id       # Detection.NO_ID when idle
int32 track_id               # the local track the LEA locked onto, NO_ID if none
uint32 decision_step         # AssignmentArray.decision_step this task came from

float32 confidence           # current confidence of the task's target (0 when not seen)
float32 start_confidence     # confidence when the task started (0 when not seen then)
float32 best_confidence      # highest confidence reached in this task
uint32 steps                 # actions taken in this task
uint32 max_steps             # the step budget

uint8 last_action_type       # ACTION_*
float32 last_action_duration # s
string message
