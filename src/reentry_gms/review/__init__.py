"""The Rerun review's content without Rerun or ROS: what a step holds (``steps``), its fixed
look and scales (``style``), the roots view's geometry with the MIL-F-8785C boundaries
(``geometry``), the cockpit frame rule and y range
(``cockpit``), the advisory log's transitions (``events``). The ROS
package converts messages into these steps and logs them
(``reentry_gms.review.recording``)."""
