namespace Clumsy.Sim.Missions;

/// <summary>What a <c>line</c> does when its obstacle condition stops it: wait until clear, then (optionally) drive on to dst.</summary>
/// <param name="WaitClear">The wait (a <c>WaitForClearance</c>).</param>
/// <param name="Resume">Whether to re-plan the rest of the segment from the vehicle's pose to dst afterwards.</param>
/// <param name="MaxStops">How many obstacle stops the action recovers from before it fails.</param>
internal sealed record ObstacleRecovery(WaitClearAction WaitClear, bool Resume, int MaxStops);
