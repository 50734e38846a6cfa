"""``kbtool render``: synthetic image sets with ground truth from the knowledge base."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import typer

from kbtool.cli.numbers import parse_pose, parse_vec3
from kbtool.cli.options import DEFAULT_KB, DEFAULT_ROBOT, KbOption, RobotOption, given_or_default
from kbtool.cli.output import Format, echo_json, handle_errors, shown_path
from kbtool.cli.progress import loading_knowledge, progress_bar, working
from kbtool.cli.ranges import bounds

if TYPE_CHECKING:
    import numpy as np

    from kbtool.tasks.render_set import ImageFormat, Layout


@handle_errors
def render_command(
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder of the new image set.")],
    kb_path: KbOption = DEFAULT_KB,
    robot_path: RobotOption = DEFAULT_ROBOT,
    layout: Annotated[
        str, typer.Option(help="stereo (with depth), rgbd (BOP scene) or mono.")
    ] = "stereo",
    frames: Annotated[int, typer.Option(**bounds("--frames"))] = 10,
    seed: Annotated[int, typer.Option(**bounds("--seed"), help="Seed of every random choice.")] = 0,
    spot: Annotated[
        str | None, typer.Option(help="Where the robot stands (spot or instance/spot).")
    ] = None,
    look_at: Annotated[
        str | None, typer.Option(help="Comma-separated instances to look at.")
    ] = None,
    randomize: Annotated[
        bool, typer.Option(help="Place movable objects at random on their surfaces.")
    ] = False,
    distractors: Annotated[
        int, typer.Option(**bounds("--distractors"), help="Random extra objects per frame.")
    ] = 0,
    hide: Annotated[
        str | None, typer.Option(help="Comma-separated instances to leave out.")
    ] = None,
    pose: Annotated[
        list[str] | None, typer.Option(help="NAME=x,y,z[,yaw]: place an instance (world frame).")
    ] = None,
    light_dir: Annotated[
        str, typer.Option(help="x,y,z towards the light (world).")
    ] = "-0.4,0.3,1.0",
    light_intensity: Annotated[float, typer.Option(**bounds("--light-intensity"))] = 0.85,
    ambient: Annotated[float, typer.Option(**bounds("--ambient"))] = 0.35,
    light_color: Annotated[
        str, typer.Option(help="r,g,b tint of the light, e.g. 1,0.8,0.55 for warm.")
    ] = "1,1,1",
    shadows: Annotated[bool, typer.Option(help="Cast shadows.")] = True,
    noise: Annotated[
        float, typer.Option(**bounds("--noise"), help="Pixel noise std [8-bit levels].")
    ] = 2.0,
    blur: Annotated[float, typer.Option(**bounds("--blur"), help="Gaussian blur std [px].")] = 0.6,
    brightness: Annotated[float, typer.Option(**bounds("--brightness"), help="Sensor gain.")] = 1.0,
    depth_noise: Annotated[
        float, typer.Option(**bounds("--depth-noise"), help="Depth noise std [m].")
    ] = 0.0,
    texture: Annotated[
        float,
        typer.Option(**bounds("--texture"), help="Surface texture amplitude."),
    ] = 0.35,
    histogram_colors: Annotated[
        bool, typer.Option(help="Draw surface colours from each object's histogram.")
    ] = False,
    image_format: Annotated[str, typer.Option(help="png or jpg for colour images.")] = "png",
    overwrite: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
    fmt: Annotated[
        Format, typer.Option("--format", "-f", help="text or json report.")
    ] = Format.text,
) -> None:
    """Render a synthetic image set with BOP ground truth, from the knowledge base.

    The robot stands at a spot and looks at the target with its head cameras;
    every frame jitters the head a little. The set is written as a whole or not at all.
    """
    with working("loading the renderer"):  # numpy, trimesh and the renderer take seconds
        from kbtool.geometry.transforms import make_transform, rpy_to_matrix
        from kbtool.knowledge.robot_loading import load_robot
        from kbtool.scene.shading import Lighting, Sensor, Texture
        from kbtool.tasks.render_set import RenderOptions, render_image_set

    poses: dict[str, np.ndarray] = {}
    for p in pose or []:
        name, (x, y, z, yaw) = parse_pose(p)
        poses[name] = make_transform(rpy_to_matrix([0, 0, yaw]), [x, y, z])
    options = RenderOptions(  # it checks the choices (layout, image_format)
        layout=cast("Layout", layout),
        frames=frames,
        seed=seed,
        spot=spot,
        look_at=look_at.split(",") if look_at else None,
        randomize=randomize,
        distractors=distractors,
        hide=hide.split(",") if hide else [],
        poses=poses,
        histogram_colors=histogram_colors,
        image_format=cast("ImageFormat", image_format),
        lighting=Lighting(
            parse_vec3(light_dir, "--light-dir"),
            light_intensity,
            ambient,
            parse_vec3(light_color, "--light-color", limit=10.0),
            shadows,
        ),
        sensor=Sensor(noise, blur, brightness, depth_noise),
        texture=Texture(amplitude=texture),
    )
    kb = loading_knowledge(given_or_default(kb_path, DEFAULT_KB, "--kb"))
    robot = load_robot(given_or_default(robot_path, DEFAULT_ROBOT, "--robot"))
    with progress_bar("rendering", frames) as update:
        update(0, frames)  # piped: a line now, not only when the first frame is done
        report = render_image_set(kb, robot, options, out, overwrite=overwrite, progress=update)
    if fmt is Format.json:
        echo_json(
            {
                "out": str(report.out),
                "frames": report.frames,
                "seconds": report.seconds,
                "seconds_per_frame": report.seconds_per_frame,
                "layout": layout,
            }
        )
    else:
        typer.echo(
            f"wrote {report.frames} {layout} frames to {shown_path(report.out)} "
            f"in {report.seconds:.1f} s ({report.seconds_per_frame:.2f} s per frame)"
        )
