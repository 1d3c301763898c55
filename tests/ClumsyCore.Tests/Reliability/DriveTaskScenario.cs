using System.Globalization;
using System.Text;
using CsCheck;

namespace ClumsyCore.Tests.Reliability;

/// <summary>Who stops the task from outside, if anyone.</summary>
internal enum StopperKind
{
    None,
    StopToken,
    DriveStop,
}

/// <summary>
/// One stop condition: at poll <c>i</c> (0-based) it ends (MoveNext false) when <c>i ≥ EndAfter</c>,
/// else throws when <c>i == ThrowAt</c>, else yields <c>i ≥ FireAt</c>. <see cref="Never"/> disables each.
/// </summary>
internal sealed record ConditionSpec(int? ExplicitId, int FireAt, int ThrowAt, int EndAfter)
{
    public const int Never = int.MaxValue;

    public override string ToString()
    {
        var sb = new StringBuilder("cond(");
        sb.Append(ExplicitId is int id ? $"id={id}" : "auto");
        if (FireAt != Never)
        {
            sb.Append(CultureInfo.InvariantCulture, $" fire@{FireAt}");
        }

        if (ThrowAt != Never)
        {
            sb.Append(CultureInfo.InvariantCulture, $" throw@{ThrowAt}");
        }

        if (EndAfter != Never)
        {
            sb.Append(CultureInfo.InvariantCulture, $" end@{EndAfter}");
        }

        return sb.Append(')').ToString();
    }
}

/// <summary>
/// A random DriveTask scenario in virtual time: a movement of <see cref="Length"/> ticks writing
/// every drive each tick, which may throw at <see cref="ThrowTick"/> and stall (sleep on the clock
/// inside <c>MoveNext()</c>) at <see cref="StallTick"/>; 0–3 conditions; an optional stop from a
/// helper participant; the interval and the watchdog timeout.
/// </summary>
internal sealed record DriveTaskScenario(
    int Drives,
    int IntervalMs,
    int TimeoutMs,
    int Length,
    int ThrowTick,
    int StallTick,
    int StallMs,
    bool WriteAfterStall,
    ConditionSpec[] Conditions,
    StopperKind Stopper,
    int StopAtMs,
    bool Shared = false)
{
    public const int None = -1;

    /// <summary>The generator: every field in the ranges of the reliability brief.</summary>
    /// <remarks>
    /// Besides uniform draws, it aims at the boundaries where bugs live: very short movements, a
    /// stall at the first or last tick or one that ends exactly when the watchdog is due, a throw in
    /// the stalled tick, and stops on a tick slot (the same instant as a tick, a poll or the end).
    /// </remarks>
    public static Gen<DriveTaskScenario> Gen { get; } =
        from drives in CsCheck.Gen.Int[1, 3]
        from interval in CsCheck.Gen.Int[1, 100]
        from timeout in CsCheck.Gen.Int[interval + 1, 1000]
        from length in CsCheck.Gen.Frequency((1, CsCheck.Gen.Int[1, 3]), (4, CsCheck.Gen.Int[1, 200]))
        from stallTick in CsCheck.Gen.Frequency(
            (4, CsCheck.Gen.Const(None)),
            (2, CsCheck.Gen.Int[0, length - 1]),
            (1, CsCheck.Gen.Const(0)),
            (1, CsCheck.Gen.Const(length - 1)))
        from stallMs in CsCheck.Gen.Frequency(
            (4, CsCheck.Gen.Int[0, 1000]),
            (1, CsCheck.Gen.Int[0, 1000 / interval].Select(k => k * interval)),
            (1, CsCheck.Gen.Const(stallTick == 0 ? timeout : timeout - interval)),
            (1, CsCheck.Gen.Const(stallTick == 0 ? timeout - 1 : timeout - interval - 1)))
        from writeAfterStall in CsCheck.Gen.Bool
        from throwTick in CsCheck.Gen.Frequency(
            (6, CsCheck.Gen.Const(None)),
            (2, CsCheck.Gen.Int[0, length - 1]),
            (1, CsCheck.Gen.Const(stallTick)))
        let polls = length + (stallTick == None ? 0 : (stallMs / interval)) + 3
        from conditions in ConditionGen(polls).Array[0, 3]
        from stopper in CsCheck.Gen.Frequency((2, CsCheck.Gen.Const(StopperKind.None)), (1, CsCheck.Gen.Const(StopperKind.StopToken)), (1, CsCheck.Gen.Const(StopperKind.DriveStop)))
        let stopHorizon = ((length + 1) * interval) + (stallTick == None ? 0 : stallMs)
        from stopAt in CsCheck.Gen.Frequency(
            (2, CsCheck.Gen.Int[0, stopHorizon]),
            (1, CsCheck.Gen.Int[0, (stopHorizon / interval) + 1].Select(k => k * interval)))
        from shared in CsCheck.Gen.Frequency((2, CsCheck.Gen.Const(false)), (1, CsCheck.Gen.Const(true)))
        select new DriveTaskScenario(
            drives,
            interval,
            timeout,
            length,
            throwTick,
            stallTick,
            stallTick == None ? 0 : Math.Max(0, stallMs),
            stallTick != None && writeAfterStall,
            conditions,
            stopper,
            stopper == StopperKind.None ? 0 : stopAt,
            shared);

    public override string ToString()
    {
        var sb = new StringBuilder(Shared ? "shared-scheduler " : string.Empty);
        sb.Append(CultureInfo.InvariantCulture, $"drives={Drives} P={IntervalMs}ms T={TimeoutMs}ms N={Length}");
        if (ThrowTick != None)
        {
            sb.Append(CultureInfo.InvariantCulture, $" throw@{ThrowTick}");
        }

        if (StallTick != None)
        {
            sb.Append(CultureInfo.InvariantCulture, $" stall@{StallTick}={StallMs}ms{(WriteAfterStall ? "+write" : string.Empty)}");
        }

        foreach (ConditionSpec c in Conditions)
        {
            sb.Append(' ').Append(c);
        }

        if (Stopper != StopperKind.None)
        {
            sb.Append(CultureInfo.InvariantCulture, $" {Stopper}@{StopAtMs}ms");
        }

        return sb.ToString();
    }

    private static Gen<ConditionSpec> ConditionGen(int polls)
    {
        Gen<int> maybe = CsCheck.Gen.Frequency((1, CsCheck.Gen.Const(ConditionSpec.Never)), (1, CsCheck.Gen.Int[0, polls]));
        Gen<int?> id = CsCheck.Gen.Frequency((2, CsCheck.Gen.Const((int?)null)), (1, CsCheck.Gen.Int[1, 5].Select(i => (int?)i)));
        return from explicitId in id
               from fireAt in maybe
               from throwAt in CsCheck.Gen.Frequency((3, CsCheck.Gen.Const(ConditionSpec.Never)), (1, CsCheck.Gen.Int[0, polls]))
               from endAfter in maybe
               select new ConditionSpec(explicitId, fireAt, throwAt, endAfter);
    }
}

/// <summary>What ends a task, as the model sees it.</summary>
internal enum ModelCause
{
    Completed,
    MovementThrew,
    ConditionFired,
    ConditionThrew,
    StopToken,
    DriveStop,
    Watchdog,
}

/// <summary>The outcome the model predicts for a <see cref="DriveTaskScenario"/>.</summary>
internal sealed class ExpectedOutcome
{
    public ModelCause Cause { get; set; }

    /// <summary>Virtual time (ns) at which the cause was decided.</summary>
    public long CauseTime { get; set; }

    /// <summary>Virtual time (ns) at which Wait() returns: the cause, or the end of a stall in progress.</summary>
    public long EndTime { get; set; }

    /// <summary>The firing condition's id (ConditionFired) or the index of the throwing condition (ConditionThrew).</summary>
    public int ConditionId { get; set; }

    public int ThrowingCondition { get; set; } = -1;

    /// <summary>The id each condition got, or null when DoUntil refused it (duplicate id).</summary>
    public int?[] ConditionIds { get; set; } = [];

    public int MovementMoveNexts { get; set; }

    public int[] ConditionMoveNexts { get; set; } = [];

    /// <summary>Condition rounds completed without a throw (statistics).</summary>
    public int ConditionRounds { get; set; }

    /// <summary>The movement's exception came after the stop and is only in SuppressedExceptions / the stop's inner exception.</summary>
    public bool MovementThrowSuppressed { get; set; }

    public long RefusedWrites { get; set; }

    public long WatchdogStops { get; set; }

    /// <summary>Whether the watchdog's rule (b) zeroed the drives right after a normal end.</summary>
    public bool RuleBFired { get; set; }

    /// <summary>Whether a DriveStop() landed in the very instant of a normal end, zeroing the drives.</summary>
    public bool StopperZeroedAfterEnd { get; set; }

    /// <summary>Speed of the last accepted write (normal end only).</summary>
    public double LastSpeed { get; set; }

    public long Overruns { get; set; }

    public long MissedSlots { get; set; }

    public bool DrivesZero => Cause != ModelCause.Completed || RuleBFired || StopperZeroedAfterEnd;

    public override string ToString() =>
        $"{Cause} at {CauseTime / 1e6:0.###} ms, Wait returns at {EndTime / 1e6:0.###} ms, movement MoveNexts {MovementMoveNexts}, conditions [{string.Join(",", ConditionMoveNexts)}] ids [{string.Join(",", ConditionIds.Select(i => i?.ToString(CultureInfo.InvariantCulture) ?? "refused"))}], refused writes {RefusedWrites}, watchdog stops {WatchdogStops}, suppressed {MovementThrowSuppressed}, overruns {Overruns}";
}

/// <summary>
/// An independent model of the DriveTask contract, run on the scenario description alone: it
/// simulates the tick schedule and decides which cause comes first.
/// </summary>
/// <remarks>
/// <para>Contract rules (docs/ARCHITECTURE.md: "The tick engine", "How a DriveTask ends", "The watchdog and the safety chain"): ticks at <c>t0 + kP</c>; an overrunning tick pushes the next
/// one to the next slot in phase; conditions are polled at every slot, independently of the
/// movement, after the movement's tick of the same slot; the watchdog stops the task when
/// <c>now − lastCompletedCycle ≥ timeout</c>; the first cause wins; after a non-normal end no
/// write reaches a drive.</para>
/// <para>Tie-breaks inside one instant of virtual time (the virtual clock wakes the waiters of one
/// instant in registration order): watchdog, then the movement's loop, then the conditions, then
/// the stopper. Within one condition round, conditions run in registration order: the first to
/// throw faults the task at once (later ones are not polled); otherwise the lowest id that yields
/// true wins.</para>
/// <para>On a shared <see cref="DriveTaskScheduler"/> worker the movement and the conditions share
/// one thread, so a movement stalled inside <c>MoveNext()</c> holds up its conditions (the
/// documented difference): the stalled slot's round runs when the stall ends, slots inside the
/// stall are skipped. Everything else is the same.</para>
/// </remarks>
internal static class DriveTaskModel
{
    private const int Watchdog = 1;
    private const int Loop = 2;
    private const int Conditions = 3;
    private const int Stopper = 4;

    public static long Ms(long ms) => ms * 1_000_000;

    public static ExpectedOutcome Predict(DriveTaskScenario sc)
    {
        long p = Ms(sc.IntervalMs);
        long timeout = Ms(sc.TimeoutMs);
        long stall = Ms(sc.StallMs);
        var ex = new ExpectedOutcome();

        // Condition ids, as DoUntil hands them out (explicit ids may collide and be refused).
        int n = sc.Conditions.Length;
        var ids = new int?[n];
        var used = new HashSet<int>();
        int next = 1;
        for (int i = 0; i < n; i++)
        {
            int want = sc.Conditions[i].ExplicitId ?? next;
            if (used.Add(want))
            {
                ids[i] = want;
                next = Math.Max(next, want + 1);
            }
        }

        ex.ConditionIds = ids;
        bool anyCondition = ids.Any(i => i is not null);

        // The movement's events, in its own order.
        var events = new List<Event>();
        long slot = 0;
        long stallEnd = -1;
        long stallSlot = -1;
        long stallNextDeadline = 0;
        for (int k = 0; k <= sc.Length; k++)
        {
            long t = slot * p;
            events.Add(new Event(t, Loop, 4L * k, EventKind.TickStart, k));
            if (k == sc.Length || (k == sc.ThrowTick && k != sc.StallTick))
            {
                break;
            }

            long end = t;
            if (k == sc.StallTick)
            {
                end = t + stall;
                stallEnd = end;
                stallNextDeadline = (slot + 1) * p;
                stallSlot = slot;
                events.Add(new Event(end, Loop, (4L * k) + 1, EventKind.StallEnd, k));
                if (k == sc.ThrowTick)
                {
                    break;
                }
            }

            long nextSlot = slot + 1;
            if (end > nextSlot * p)
            {
                nextSlot = (end + p - 1) / p;
            }

            slot = nextSlot;
        }

        long horizon = events[^1].Time;
        if (anyCondition)
        {
            for (long j = 0; j * p <= horizon; j++)
            {
                if (sc.Shared && stallSlot >= 0 && j * p >= stallSlot * p && j * p < stallEnd)
                {
                    // On a shared worker the stalled MoveNext() holds up the conditions: the round of
                    // the stalled slot runs late, right after the stall (before the next tick), and
                    // the slots inside the stall are not polled at all.
                    if (j == stallSlot)
                    {
                        events.Add(new Event(stallEnd, Loop, (4L * sc.StallTick) + 2, EventKind.ConditionRound, (int)j));
                    }

                    continue;
                }

                events.Add(new Event(j * p, Conditions, 0, EventKind.ConditionRound, (int)j));
            }
        }

        if (sc.Stopper != StopperKind.None)
        {
            events.Add(new Event(Ms(sc.StopAtMs), Stopper, 0, EventKind.Stop, 0));
        }

        events.Sort();

        long lastCycle = 0;
        long lastWrite = -1;
        double lastSpeed = 0;
        bool stallInProgress = false;
        var live = ids.Select(i => i is not null).ToArray();
        var polls = new int[n];
        ModelCause? cause = null;
        long causeTime = 0;
        foreach (Event e in events)
        {
            if (lastCycle + timeout <= e.Time)
            {
                cause = ModelCause.Watchdog;
                causeTime = lastCycle + timeout;
                break;
            }

            causeTime = e.Time;
            switch (e.Kind)
            {
                case EventKind.TickStart:
                    ex.MovementMoveNexts++;
                    if (e.Index == sc.Length)
                    {
                        cause = ModelCause.Completed;
                        lastCycle = e.Time;
                        break;
                    }

                    lastWrite = e.Time;
                    lastSpeed = 100 + e.Index;
                    if (e.Index == sc.StallTick)
                    {
                        stallInProgress = true;
                    }
                    else if (e.Index == sc.ThrowTick)
                    {
                        cause = ModelCause.MovementThrew;
                    }
                    else
                    {
                        lastCycle = e.Time;
                    }

                    break;

                case EventKind.StallEnd:
                    stallInProgress = false;
                    if (sc.WriteAfterStall)
                    {
                        lastWrite = e.Time;
                        lastSpeed = 1000 + e.Index;
                    }

                    if (e.Index == sc.ThrowTick)
                    {
                        cause = ModelCause.MovementThrew;
                    }
                    else
                    {
                        lastCycle = e.Time;
                        if (e.Time > stallNextDeadline)
                        {
                            ex.Overruns = 1;
                            ex.MissedSlots = ((e.Time + p - 1) / p) - ((stallNextDeadline / p));
                        }
                    }

                    break;

                case EventKind.ConditionRound:
                    if (!live.Any(l => l))
                    {
                        break;
                    }

                    int fired = int.MaxValue;
                    for (int i = 0; i < n && cause is null; i++)
                    {
                        if (!live[i])
                        {
                            continue;
                        }

                        ConditionSpec c = sc.Conditions[i];
                        int poll = polls[i]++;
                        if (poll >= c.EndAfter)
                        {
                            live[i] = false;
                        }
                        else if (poll == c.ThrowAt)
                        {
                            cause = ModelCause.ConditionThrew;
                            ex.ThrowingCondition = i;
                        }
                        else if (poll >= c.FireAt)
                        {
                            fired = Math.Min(fired, ids[i]!.Value);
                        }
                    }

                    if (cause is null)
                    {
                        ex.ConditionRounds++;
                        if (fired != int.MaxValue)
                        {
                            cause = ModelCause.ConditionFired;
                            ex.ConditionId = fired;
                        }
                    }

                    break;

                case EventKind.Stop:
                    cause = sc.Stopper == StopperKind.StopToken ? ModelCause.StopToken : ModelCause.DriveStop;
                    break;
            }

            if (cause is not null)
            {
                break;
            }
        }

        ex.Cause = cause ?? throw new InvalidOperationException("The model found no end: " + sc);
        ex.CauseTime = causeTime;
        ex.ConditionMoveNexts = polls;
        ex.EndTime = causeTime;
        ex.LastSpeed = lastSpeed;
        if (stallInProgress && ex.Cause is not (ModelCause.Completed or ModelCause.MovementThrew))
        {
            // The stop landed while MoveNext() was blocked: the loop finishes it first. Its late
            // write is refused; an exception it throws now comes after the decided outcome.
            ex.EndTime = stallEnd;
            if (sc.WriteAfterStall)
            {
                ex.RefusedWrites = sc.Drives;
            }

            if (sc.ThrowTick == sc.StallTick)
            {
                ex.MovementThrowSuppressed = true;
            }
            else if (stallEnd > stallNextDeadline)
            {
                ex.Overruns = 1;
                ex.MissedSlots = ((stallEnd + p - 1) / p) - (stallNextDeadline / p);
            }
        }

        if (ex.Cause == ModelCause.Watchdog)
        {
            ex.WatchdogStops = 1;
        }

        if (ex.Cause == ModelCause.Completed)
        {
            // The stopper, due in this very instant, runs after the loop but before Wait() returns.
            ex.StopperZeroedAfterEnd = sc.Stopper == StopperKind.DriveStop && Ms(sc.StopAtMs) == causeTime;

            // Rule (b): no task, a non-zero command older than the timeout.
            if (!ex.StopperZeroedAfterEnd && causeTime - lastWrite >= timeout)
            {
                ex.RuleBFired = true;
                ex.WatchdogStops = 1;
            }
        }

        return ex;
    }

    private enum EventKind
    {
        TickStart,
        StallEnd,
        ConditionRound,
        Stop,
    }

    private readonly record struct Event(long Time, int Order, long Sub, EventKind Kind, int Index) : IComparable<Event>
    {
        public int CompareTo(Event other)
        {
            int c = Time.CompareTo(other.Time);
            if (c != 0)
            {
                return c;
            }

            c = Order.CompareTo(other.Order);
            return c != 0 ? c : Sub.CompareTo(other.Sub);
        }
    }
}
