"""``baxter_ctrl inspect``: every figure of FORMULATION.md section 3 at one pose."""

from __future__ import annotations

import numpy as np

from ..factory import build_constrained_arm, constraint_plane, off_plane_refusal
from ..model.constrained_jacobian import Evaluation
from ..params import ControllerConfig


def inspect_pose(config: ControllerConfig, q: np.ndarray) -> dict:
    """
    Return the JSON-ready report of the evaluation at ``q`` [rad] (SI units).

    With it the constraint plane a run starting at ``q`` would take (`constraint_plane`),
    in the base frame: its point, its rows ``H_B``, ``C``'s distance from it, and why
    such a run would be refused ('' if it would not).
    """
    system = build_constrained_arm(config)
    evaluation = system.evaluate(q)
    plane = constraint_plane(config, system, evaluation)
    return {**evaluation_report(evaluation),
            'constraint_plane_point_m': plane.p_C0.tolist(),
            'constraint_plane_normals': plane.H_B.tolist(),
            'constraint_plane_given': bool(config.constraint_plane_point),
            'constraint_plane_distance_m': plane.distance_m(evaluation.constraint_position_m),
            'start_refusal': off_plane_refusal(config, plane, evaluation)}


def evaluation_report(ev: Evaluation) -> dict:
    """Return the fields `baxter_ctrl inspect --json` prints."""
    return {
        'q': ev.q.tolist(),
        'w_M': ev.w_M,
        'w_C': ev.w_C,
        'w_C_damped': ev.w_C_damped,
        'grad_w_M': ev.grad_w_M.tolist(),
        'grad_w_C': ev.grad_w_C.tolist(),
        'grad_w_C_damped': ev.grad_w_C_damped.tolist(),
        'J_C_singular_values': ev.sigma_J_C.tolist(),
        'J_er_singular_values': ev.sigma_J_er.tolist(),
        'tool_position_m': ev.tool_position_m.tolist(),
        'constraint_position_m': ev.constraint_position_m.tolist(),
        'constraint_normals_base': ev.constraint_normals_base.tolist(),
        'constraint_jacobian': ev.constraint_jacobian.tolist(),
        'constrained_jacobian': ev.constrained_jacobian,
    }


def format_report(report: dict) -> str:
    """Format a readable summary of `evaluation_report`."""
    def vec(values, scale=1.0, fmt='{:+.4f}'):
        return '[' + ', '.join(fmt.format(v * scale) for v in values) + ']'
    lines = [
        f"q [rad]                 {vec(report['q'])}",
        f"tool position [mm]      {vec(report['tool_position_m'], 1e3, '{:.1f}')}  (base frame)",
        f"w_M                     {report['w_M']:.6g}",
        f"w_C ({report['constrained_jacobian']})          {report['w_C']:.6g}",
        f"w_C damped              {report['w_C_damped']:.6g}",
        f"grad w_M                {vec(report['grad_w_M'], fmt='{:+.3e}')}",
        f"grad w_C                {vec(report['grad_w_C'], fmt='{:+.3e}')}",
        f"grad w_C damped         {vec(report['grad_w_C_damped'], fmt='{:+.3e}')}",
        f"J_C singular values [m] {vec(report['J_C_singular_values'])}",
        f"C position [mm]         {vec(report['constraint_position_m'], 1e3, '{:.1f}')}  "
        '(base frame)',
        'H J_C (constraint rows) ' + '; '.join(vec(r) for r in report['constraint_jacobian']),
    ]
    if 'constraint_plane_point_m' in report:
        source = ('given' if report['constraint_plane_given']
                  else 'through C here, as a run starting here')
        lines += [
            f'constraint plane ({source}):',
            f"  point [mm]            {vec(report['constraint_plane_point_m'], 1e3, '{:.1f}')}"
            '  (base frame)',
            '  normals H_B           '
            + '; '.join(vec(r) for r in report['constraint_plane_normals']) + '  (base frame)',
            f"  C's distance [mm]     {report['constraint_plane_distance_m'] * 1e3:.3f}",
        ]
        if report['constraint_plane_given']:
            lines.append('  C normals here H R_C^T ' + '; '.join(
                vec(r) for r in report['constraint_normals_base']) + '  (base frame)')
        if report['start_refusal']:
            lines.append(f"  a run would not start here: {report['start_refusal']}")
    return '\n'.join(lines)
