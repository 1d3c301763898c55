using System.Text.Json;
using ClumsyCore;

namespace Clumsy.Vda5050;

/// <summary>
/// The node actions of an order (§6.8, §6.10.2, §6.11), simulated: announced WAITING when the order
/// (or update) is accepted, triggered in array order when their node is traversed, and ended by time.
/// <c>wait</c> takes its <c>duration</c> parameter (s); <c>pick</c> and <c>drop</c> take the load
/// handling time and change <see cref="Loads"/> when they finish (a drop without a load FAILS).
/// Blocking (§6.6.6): a HARD action starts only when no other action runs, and no other starts
/// while it runs; HARD and SOFT actions keep the vehicle from driving on until they have ended;
/// NONE actions run on while it drives.
/// </summary>
/// <remarks><b>Threads.</b> Not thread-safe: owned by a <see cref="Vda5050Vehicle"/>, used under its lock.</remarks>
internal sealed class NodeActionRunner(TimeSpan loadHandlingTime)
{
    /// <summary>The node action types this runner performs.</summary>
    public static readonly IReadOnlySet<string> Types = new HashSet<string>(StringComparer.Ordinal) { "wait", "pick", "drop" };

    private readonly List<(VdaAction Action, ActionState State)> _queue = [];
    private readonly List<(VdaAction Action, ActionState State, long End)> _running = [];
    private readonly List<ActionState> _announced = [];

    /// <summary>The loads on the vehicle.</summary>
    public List<Load> Loads { get; } = [];

    /// <summary>Whether a triggered SOFT or HARD action has not ended: the vehicle must not drive.</summary>
    public bool BlocksDriving => _queue.Count > 0 || _running.Any(r => r.Action.BlockingType != BlockingType.None);

    /// <summary>Whether any action of the order has not ended (announced, triggered or running).</summary>
    public bool Busy => _announced.Count > 0 || _queue.Count > 0 || _running.Count > 0;

    /// <summary>Forgets announced actions that left the order (a horizon replaced by an update), with their states.</summary>
    public void Forget(IReadOnlySet<string> actionIds, List<ActionState> states)
    {
        _announced.RemoveAll(s => actionIds.Contains(s.ActionId));
        states.RemoveAll(s => actionIds.Contains(s.ActionId) && s.ActionStatus == ActionStatus.Waiting);
    }

    /// <summary>When the next running action ends, or null.</summary>
    public long? NextEnd => _running.Count == 0 ? null : _running.Min(r => r.End);

    /// <summary>The <c>duration</c> of a wait action in seconds, or null when it has none that is a positive number.</summary>
    public static double? WaitDuration(VdaAction a)
    {
        ActionParameter? p = a.ActionParameters?.FirstOrDefault(x => x.Key == "duration");
        return p is not null && p.Value.ValueKind == JsonValueKind.Number && p.Value.GetDouble() is > 0 and var d && double.IsFinite(d) ? d : null;
    }

    /// <summary>Adds WAITING states for the actions of <paramref name="nodes"/> (§6.10.6: all actions of the order).</summary>
    public void Announce(IEnumerable<Node> nodes, List<ActionState> states)
    {
        foreach (VdaAction a in nodes.SelectMany(n => n.Actions))
        {
            var s = new ActionState { ActionId = a.ActionId, ActionType = a.ActionType, ActionDescription = a.ActionDescription, ActionStatus = ActionStatus.Waiting };
            states.RemoveAll(x => x.ActionId == a.ActionId);
            states.Add(s);
            _announced.Add(s);
        }
    }

    /// <summary>The node was traversed: its actions are triggered, in order.</summary>
    public void Trigger(Node node)
    {
        foreach (VdaAction a in node.Actions)
        {
            ActionState? s = _announced.FirstOrDefault(x => x.ActionId == a.ActionId);
            if (s is not null)
            {
                _announced.Remove(s);
                _queue.Add((a, s));
            }
        }
    }

    /// <summary>Ends what is due and starts what may start. Returns whether an action state changed.</summary>
    public bool Step(long now, List<Vda5050Error> errors)
    {
        bool changed = false;
        for (int i = _running.Count - 1; i >= 0; i--)
        {
            if (_running[i].End <= now)
            {
                Finish(_running[i].Action, _running[i].State, errors);
                _running.RemoveAt(i);
                changed = true;
            }
        }

        while (_queue.Count > 0)
        {
            (VdaAction a, ActionState s) = _queue[0];
            bool hardRunning = _running.Any(r => r.Action.BlockingType == BlockingType.Hard);
            if (hardRunning || (a.BlockingType == BlockingType.Hard && _running.Count > 0))
            {
                break;
            }

            _queue.RemoveAt(0);
            changed = true;
            if (a.ActionType == "drop" && Loads.Count == 0)
            {
                Fail(a, s, "there is no load to drop", errors);
                continue;
            }

            double seconds = a.ActionType == "wait" ? WaitDuration(a) ?? 0 : loadHandlingTime.TotalSeconds;
            s.ActionStatus = ActionStatus.Running;
            _running.Add((a, s, now + DriveClock.ToNanoseconds(TimeSpan.FromSeconds(seconds))));
            if (a.BlockingType == BlockingType.Hard)
            {
                break; // the only action at that time
            }
        }

        return changed;
    }

    /// <summary>cancelOrder (§6.6.3): every action not yet ended FAILS.</summary>
    public void CancelAll()
    {
        foreach (ActionState s in _announced.Concat(_queue.Select(q => q.State)).Concat(_running.Select(r => r.State)))
        {
            s.ActionStatus = ActionStatus.Failed;
            s.ResultDescription = "the order was cancelled";
        }

        _announced.Clear();
        _queue.Clear();
        _running.Clear();
    }

    private void Finish(VdaAction a, ActionState s, List<Vda5050Error> errors)
    {
        string? Param(string key) => a.ActionParameters?.FirstOrDefault(p => p.Key == key) is { Value.ValueKind: JsonValueKind.String } p ? p.Value.GetString() : null;
        switch (a.ActionType)
        {
            case "pick":
                Loads.Add(new Load { LoadId = Param("loadId"), LoadType = Param("loadType"), LoadPosition = Param("lhd") });
                break;
            case "drop":
                string? id = Param("loadId");
                int i = id is null ? Loads.Count - 1 : Loads.FindIndex(l => l.LoadId == id);
                if (i < 0)
                {
                    Fail(a, s, $"there is no load {id} to drop", errors);
                    return;
                }

                Loads.RemoveAt(i);
                break;
        }

        s.ActionStatus = ActionStatus.Finished;
    }

    private static void Fail(VdaAction a, ActionState s, string why, List<Vda5050Error> errors)
    {
        s.ActionStatus = ActionStatus.Failed;
        s.ResultDescription = why;
        errors.Add(new Vda5050Error
        {
            ErrorType = ErrorTypes.ActionFailed,
            ErrorLevel = ErrorLevel.Warning,
            ErrorDescription = $"Action {a.ActionId} ({a.ActionType}) failed: {why}.",
            ErrorReferences = [new("actionId", a.ActionId), new("actionType", a.ActionType)],
        });
    }
}
