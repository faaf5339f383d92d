# All detections of one camera image.
std_msgs/Header header       # stamp of the image the detections come from; frame_id camN_optical_frame
string camera_id
uint32 image_width           # px, size of the image the boxes refer to
uint32 image_height
Detection[] detections
