"""What can be known from an observation alone: point clouds, labels, extents, the tool in hand.

One library for the Vision Module and the heuristic agents — one rule each, tested once;
never reads simulator ground truth. Frames and units: robot base frame, metres. The small
public API, by module (import from the module; this package imports nothing, so that
open3d loads only where normals are used):

``pointcloud``
    ``SceneCloud(observation)`` — the back-projected view; ``.object(label) -> ObjectCloud``
    (points, pixels, pixel normals, area weights of one segment), ``.mask(label)``;
    ``backproject``, ``project``, ``lift_pixel``, ``pixel_normals``, ``area_weights``.
``words``
    the words of object names: ``singular``, ``words_of``, ``slug``, ``head_noun``,
    ``in_category``; ``SYNONYMS``, ``COLOURS``, ``CATEGORIES``.
``labels``
    the phrase → label rule: ``label_forms``, ``find_mentions(tokens, labels)`` (in a
    sentence), ``resolve_label(phrase, labels) -> label`` / ``candidate_labels`` (a whole
    phrase; errors list the visible or competing labels), ``other_label`` ("use the other …").
``keypoint_names``
    ``split_keypoint(name, labels) -> KeypointName``, ``parse_part(words) -> PartQuery``.
``extents``
    the object measurer: ``object_extents(scene, label) -> ObjectExtents`` with ``top_z``,
    ``bottom_z``, ``support_z`` (the surface it stands on), ``underside_z``, ``mid_z``,
    ``height_m``, ``footprint`` (minimum-area rectangle seen from above, completed under
    objects lying on it), ``width_m``/``width_yaw``/``length_m``/``roundness``, ``center``;
    ``visible_extents`` (no completion), ``extent_along``, ``resting_on``;
    ``depth_noise_m`` (the sensor's noise measured on the surface around an object).
``bulk``
    ``fitted_bulk(scene, label) -> BulkFit | None``: the sphere (resting on its support) or
    upright ellipsoid the points form — the body centre both grounder and agents use.
``heightmap``
    ``height_map(points) -> HeightMap``: the highest point per square cell seen from above.
``held``
    the tool in hand: ``held_label(scene)``, ``tool_frame(observation)``, ``working_end``.
``phrases``
    feedback words: ``find_direction`` (base-frame directions, "too" turns them round),
    ``find_amount`` (numbers with units of :mod:`common.contracts.units`), ``find_adjustment``.
``shapes``
    ``min_area_rect -> OrientedRect``, ``calipers``, ``fit_circle``, ``fit_sphere``,
    ``fit_resting_sphere``, ``fit_upright_ellipsoid``, ``principal_direction``, ``angle_between``.
``normals`` (open3d)
    ``local_normal(points, at, camera)``, ``point_normals``, ``dominant_direction``,
    ``fit_plane``, ``flat_patch``/``flat_normal`` (one plane through every point of a patch).
"""
