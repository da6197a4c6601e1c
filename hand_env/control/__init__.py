"""Control: the action codec, the joint, fingertip and arm controllers, and the fingertip IK."""
