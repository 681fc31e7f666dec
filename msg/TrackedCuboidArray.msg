# All tracked objects of one image.
# header: stamp = the image's stamp; frame_id = the image's camera optical frame.
std_msgs/Header header
# Name of the model that produced the detections (its description file's name).
string model_name
# Objects, ordered by track_id.
TrackedCuboid[] cuboids
