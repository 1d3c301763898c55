using ClumsyCore;
namespace Clumsy.Sim.Missions;

/// <summary>
/// <c>path</c>: <c>SteeringPathFollowing</c> along lines, arcs and NURBS curves. Tuning values left
/// null take the movement's defaults.
/// </summary>
internal sealed record PathAction(
    int Index,
    string Name,
    IReadOnlyList<ConditionSpec> Until,
    AgvPath Path,
    double BaseSpeed,
    double? Acceleration,
    double? Deceleration,
    double? LateralAcceleration,
    double? Lookahead,
    double? MaxSteer,
    double? GoalTolerance,
    double? CreepSpeed)
    : ActionSpec(Index, Name, Until)
{
    /// <inheritdoc/>
    public override string Type => "path";
}
