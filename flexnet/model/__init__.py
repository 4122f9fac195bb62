"""The mechanism model: the graph of stages and elements, the element types, poses and kinematics, elimination, statics and the linear model."""
