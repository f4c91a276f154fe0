"""What can be known from an observation alone: point clouds, labels, extents, normals.

Shared by the Vision Module and the heuristic agents; never reads simulator ground truth.
Frames and units: robot base frame, metres. The small public API, by module (import from the
module; this package imports nothing, so that open3d loads only where normals are used):

``pointcloud``
    ``SceneCloud(observation)`` — the back-projected view; ``.object(label) -> ObjectCloud``
    (points, pixels, pixel normals, area weights of one segment), ``.mask(label)``;
    ``backproject``, ``project``, ``lift_pixel``, ``pixel_normals``, ``area_weights``.
``labels``
    ``resolve_label(phrase, labels) -> label`` (synonyms, colours, plurals; errors list the
    visible or competing labels), ``candidate_labels``, ``split_keypoint(name, labels)``.
``extents``
    ``object_extents(scene, label) -> ObjectExtents`` with ``top_z``, ``bottom_z``,
    ``support_z`` (the surface it stands on), ``height_m`` (above that surface),
    ``footprint`` (minimum-area rectangle seen from above, completed under objects lying on
    it), ``footprint_center``, ``size_xy``; ``visible_extents`` (no completion),
    ``support_height``, ``resting_on``, ``height_map``.
``shapes``
    ``min_area_rect -> OrientedRect``, ``fit_circle``, ``fit_sphere``,
    ``fit_upright_ellipsoid``, ``principal_direction``, ``angle_between``.
``normals`` (open3d)
    ``local_normal(points, at, camera)``, ``point_normals``, ``dominant_direction``,
    ``fit_plane``.
"""
