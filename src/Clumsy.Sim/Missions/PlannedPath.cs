using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// The path a mission plans, per action, for measuring how far the vehicle strayed from it: a
/// <c>line</c> action's line and a <c>path</c> action's path. A tick of an action that plans no path
/// (steer, wait, …) is measured against the movement before it in the mission (where the vehicle
/// stands), or, before the first movement, the first one.
/// </summary>
internal sealed class PlannedPath
{
    private readonly Dictionary<(int Row, int Action), AgvPath> _plans = [];
    private readonly List<((int Row, int Action) Key, AgvPath Path)> _order = [];

    public PlannedPath(Mission mission)
    {
        foreach ((RowSpec row, ActionSpec action) in mission.AllActions)
        {
            AgvPath? plan = action switch
            {
                LineAction l => new AgvPath(PathSegment.Line(l.SrcX, l.SrcY, l.DstX, l.DstY)),
                PathAction p => p.Path,
                _ => null,
            };
            if (plan is not null)
            {
                _plans[(row.Index, action.Index)] = plan;
                _order.Add(((row.Index, action.Index), plan));
            }
        }
    }

    /// <summary>Signed cross-track error of (x, y) against the plan of (row, action), mm (left positive); 0 without any plan.</summary>
    public double CrossTrack(int row, int action, double x, double y) => PlanFor(row, action)?.CrossTrack(x, y) ?? 0;

    /// <summary>The cross-track error of every sample, in order.</summary>
    public double[] CrossTracks(IReadOnlyList<TickSample> samples)
    {
        var result = new double[samples.Count];
        for (int i = 0; i < samples.Count; i++)
        {
            TickSample s = samples[i];
            result[i] = CrossTrack(s.Row, s.Action, s.State.X, s.State.Y);
        }

        return result;
    }

    private AgvPath? PlanFor(int row, int action)
    {
        if (_plans.TryGetValue((row, action), out AgvPath? plan))
        {
            return plan;
        }

        AgvPath? before = null;
        foreach (((int r, int a), AgvPath p) in _order)
        {
            if (r > row || (r == row && a > action))
            {
                return before ?? p;
            }

            before = p;
        }

        return before;
    }
}
