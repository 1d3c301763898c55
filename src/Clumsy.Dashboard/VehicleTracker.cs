using System.Globalization;
using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>
/// What the dashboard keeps of one vehicle between updates: its trail, where and why it stopped, its
/// tick statistics across DriveTasks, its scene and the last command's result.
/// </summary>
/// <remarks>Used on the update thread only, except <see cref="LastResult"/> (written by request threads; a reference swap).</remarks>
internal sealed class VehicleTracker
{
    /// <summary>How far the vehicle must move before a new trail point is kept, mm.</summary>
    private const double TrailStep = 20;

    /// <summary>At most this many stops are kept (the latest).</summary>
    private const int MaxStops = 200;

    private readonly int _trailCapacity;
    private readonly Queue<TrailPoint> _trail = new();
    private readonly List<StopMark> _stops = [];
    private readonly Dictionary<long, TaskEntry> _tasks = [];

    /// <summary>The lateness buckets of the tasks that ended, merged once when each ended (ascending, as the engine gives them).</summary>
    private List<(long Lower, long Upper, long Count)> _ended = [];
    private long _endedTicks;
    private long _endedOverruns;
    private long _endedMax;

    /// <summary>All tasks' buckets at the last read, ascending (for the next read's window).</summary>
    private List<(long Lower, long Upper, long Count)> _previous = [];
    private CommandRecord? _lastResult;

    public VehicleTracker(DashboardVehicle vehicle, int trailCapacity)
    {
        Vehicle = vehicle;
        _trailCapacity = trailCapacity;
    }

    public DashboardVehicle Vehicle { get; }

    /// <summary>The frame of the last update, or null before the first.</summary>
    public VehicleFrame? Frame { get; private set; }

    /// <summary>Why the last capture failed, or null.</summary>
    public string? CaptureError { get; private set; }

    /// <summary>The scene, once captured.</summary>
    public VehicleScene? Scene { get; private set; }

    /// <summary>The <see cref="DashboardVehicle.SceneVersion"/> the scene was captured at.</summary>
    public long SceneVersionSeen { get; private set; } = long.MinValue;

    /// <summary>The trail, oldest first.</summary>
    public IReadOnlyCollection<TrailPoint> Trail => _trail;

    /// <summary>Where the vehicle stopped, oldest first.</summary>
    public IReadOnlyList<StopMark> Stops => _stops;

    /// <summary>The tick statistics of the last update.</summary>
    public TickView Ticks { get; private set; }

    /// <summary>The last command sent from the page and what it did, or null.</summary>
    public CommandRecord? LastResult
    {
        get => Volatile.Read(ref _lastResult);
        set => Volatile.Write(ref _lastResult, value);
    }

    /// <summary>Captures the vehicle; returns whether its scene changed.</summary>
    /// <param name="refreshTicks">
    /// Whether to read the running DriveTask's tick statistics this time (a scan of its histograms: the
    /// costly part of an update). The server spreads these over its updates in a large fleet; a task
    /// that ended is read at once whatever this says, so stop marks are never late.
    /// </param>
    public bool Update(bool refreshTicks = true)
    {
        bool sceneChanged = false;
        try
        {
            long version = Vehicle.SceneVersion;
            if (Scene is null || version != SceneVersionSeen)
            {
                Scene = Vehicle.CaptureScene();
                SceneVersionSeen = version;
                sceneChanged = true;
            }

            VehicleFrame frame = Vehicle.Capture();
            Frame = frame;
            CaptureError = null;
            AddTrail(frame);
            UpdateTicks(frame, refreshTicks);
        }
#pragma warning disable CA1031 // A vehicle whose reading fails must not stop the page for the others: the error is shown instead.
        catch (Exception ex)
#pragma warning restore CA1031
        {
            CaptureError = $"{ex.GetType().Name}: {ex.Message}";
        }

        return sceneChanged;
    }

    /// <summary>Forgets the trail (a replay jumped); the next update starts it again. Called under the server's lock; the trail is the update thread's, so it is cleared there.</summary>
    public void ResetTrail() => Volatile.Write(ref _resetTrail, true);

    private bool _resetTrail;

    private void AddTrail(VehicleFrame f)
    {
        if (Volatile.Read(ref _resetTrail))
        {
            Volatile.Write(ref _resetTrail, false);
            _trail.Clear();
        }

        if (_trail.Count > 0)
        {
            TrailPoint last = _lastPoint;
            double dx = f.X - last.X;
            double dy = f.Y - last.Y;
            if ((dx * dx) + (dy * dy) < TrailStep * TrailStep)
            {
                return;
            }
        }

        _lastPoint = new TrailPoint(f.Time.TotalSeconds, f.X, f.Y);
        _trail.Enqueue(_lastPoint);
        while (_trail.Count > _trailCapacity)
        {
            _trail.Dequeue();
        }
    }

    private TrailPoint _lastPoint;

    /// <summary>Merges the tasks' lateness histograms, notes the tasks that stopped, and the window's worst lateness; or takes the frame's own.</summary>
    private void UpdateTicks(VehicleFrame frame, bool refresh)
    {
        if (frame.Stops is { } stops)
        {
            _stops.Clear();
            _stops.AddRange(stops.TakeLast(MaxStops).Select(s => new StopMark(s.Time, s.X, s.Y, s.Why, s.Task)));
        }

        if (frame.Ticks is { } own)
        {
            Ticks = new TickView(own.Count, own.Overruns, own.P50Ns, own.P99Ns, own.MaxNs, own.WindowMaxNs, Fresh: true);
            return;
        }

        IReadOnlyList<DriveTask> tasks = Vehicle.DriveTasks;
        bool changed = false;
        foreach (DriveTask task in tasks)
        {
            if (_tasks.TryGetValue(task.Id, out TaskEntry? entry) && entry.Final)
            {
                continue;
            }

            bool ended = task.IsCompleted;
            if (!refresh && !ended && entry is not null)
            {
                continue; // read on its turn
            }

            entry ??= _tasks[task.Id] = new TaskEntry(task);
            DriveTaskStatistics stats = task.Statistics;
            entry.Ticks = stats.Ticks;
            entry.Overruns = stats.Overruns;
            entry.MaxNs = stats.Lateness.MaxNs;
            entry.Buckets = task.GetLatenessHistogram();
            changed = true;
            if (ended)
            {
                entry.Final = true;
                NoteStop(task, frame);
            }
        }

        if (!changed && Ticks.Count > 0)
        {
            // Nothing read: a window of its own only when the statistics were due (no tick ran), else not a new point.
            Ticks = Ticks with { WindowMaxNs = null, Fresh = refresh };
            return;
        }

        // The ended tasks' part is kept merged (each is folded in once, when it ends); the running ones are merged onto it.
        long count = _endedTicks;
        long overruns = _endedOverruns;
        long max = _endedMax;
        List<(long Lower, long Upper, long Count)> merged = _ended;
        foreach (TaskEntry e in _tasks.Values)
        {
            if (e.Final && !e.Folded)
            {
                _ended = MergeBuckets(_ended, e.Buckets);
                _endedTicks += e.Ticks;
                _endedOverruns += e.Overruns;
                _endedMax = Math.Max(_endedMax, e.MaxNs);
                e.Folded = true;
                e.Buckets = []; // no longer needed
                count += e.Ticks;
                overruns += e.Overruns;
                max = Math.Max(max, e.MaxNs);
                merged = _ended;
            }
        }

        foreach (TaskEntry e in _tasks.Values)
        {
            if (!e.Final)
            {
                merged = MergeBuckets(merged, e.Buckets);
                count += e.Ticks;
                overruns += e.Overruns;
                max = Math.Max(max, e.MaxNs);
            }
        }

        // The window: the highest bucket that gained ticks since the last read.
        long? window = null;
        int j = 0;
        foreach ((long lower, long upper, long n) in merged)
        {
            while (j < _previous.Count && _previous[j].Lower < lower)
            {
                j++;
            }

            long before = j < _previous.Count && _previous[j].Lower == lower ? _previous[j].Count : 0;
            if (n > before)
            {
                window = upper;
            }
        }

        _previous = merged;

        // Forget the folded tasks the vehicle no longer lists (a long run has one per edge); a listed one must stay known, or it would be counted again.
        if (_tasks.Count > tasks.Count + 16)
        {
            var listed = tasks.Select(t => t.Id).ToHashSet();
            foreach (long id in _tasks.Where(p => p.Value.Folded && !listed.Contains(p.Key)).Select(p => p.Key).ToList())
            {
                _tasks.Remove(id);
            }
        }
        Ticks = new TickView(count, overruns, Percentile(merged, 0.5), Percentile(merged, 0.99), max, window, Fresh: true);
    }

    /// <summary>Two ascending bucket lists merged into a new one (a bucket in both: counts added).</summary>
    private static List<(long Lower, long Upper, long Count)> MergeBuckets(List<(long Lower, long Upper, long Count)> a, IReadOnlyList<(long LowerNs, long UpperNs, int Count)> b)
    {
        var result = new List<(long Lower, long Upper, long Count)>(a.Count + b.Count);
        int i = 0;
        int k = 0;
        while (i < a.Count || k < b.Count)
        {
            if (k >= b.Count || (i < a.Count && a[i].Lower < b[k].LowerNs))
            {
                result.Add(a[i++]);
            }
            else if (i >= a.Count || b[k].LowerNs < a[i].Lower)
            {
                result.Add((b[k].LowerNs, b[k].UpperNs, b[k].Count));
                k++;
            }
            else
            {
                result.Add((a[i].Lower, a[i].Upper, a[i].Count + b[k].Count));
                i++;
                k++;
            }
        }

        return result;
    }

    /// <summary>The upper bound of the bucket where the share <paramref name="q"/> of the ticks is reached.</summary>
    private static long Percentile(List<(long Lower, long Upper, long Count)> buckets, double q)
    {
        long total = 0;
        foreach ((_, _, long n) in buckets)
        {
            total += n;
        }

        if (total == 0)
        {
            return 0;
        }

        long rank = (long)Math.Ceiling(q * total);
        long seen = 0;
        foreach ((_, long upper, long n) in buckets)
        {
            seen += n;
            if (seen >= rank)
            {
                return upper;
            }
        }

        return 0;
    }

    /// <summary>A task that ended other than by completing: a stop mark where the vehicle was then.</summary>
    private void NoteStop(DriveTask task, VehicleFrame frame)
    {
        StopReason reason = task.StopReason;
        if (reason is StopReason.Completed or StopReason.None)
        {
            return;
        }

        string why = reason switch
        {
            StopReason.ConditionFired => Vehicle is MissionDashboardVehicle m
                ? m.DescribeCondition(task)
                : string.Create(CultureInfo.InvariantCulture, $"condition {task.stopped_reason}"),
            StopReason.DriveStop => "DriveStop",
            StopReason.Watchdog => "watchdog",
            StopReason.StopRequested => Vehicle is MissionDashboardVehicle p && p.StoppedByPause(task) ? "paused" : "stopped (cancel)",
            StopReason.Faulted => "exception" + (task.Exception is { } ex ? ": " + ex.Message : string.Empty),
            _ => reason.ToString(),
        };

        // Where the vehicle was when the stop was decided: the last trail point from before it, else now.
        long t0 = frame.ClockTimestamp - DriveClock.ToNanoseconds(frame.Time);
        double at = (task.StopTimestamp - t0) / 1e9;
        (double x, double y) = (frame.X, frame.Y);
        foreach (TrailPoint p in _trail)
        {
            if (p.Time <= at)
            {
                (x, y) = (p.X, p.Y);
            }
        }

        _stops.Add(new StopMark(at, x, y, why, task.Name));
        if (_stops.Count > MaxStops)
        {
            _stops.RemoveAt(0);
        }
    }

    private sealed class TaskEntry(DriveTask task)
    {
        public DriveTask Task { get; } = task;

        public bool Final { get; set; }

        /// <summary>Whether its (final) buckets were folded into the ended tasks' part.</summary>
        public bool Folded { get; set; }

        public long Ticks { get; set; }

        public long Overruns { get; set; }

        public long MaxNs { get; set; }

        public IReadOnlyList<(long LowerNs, long UpperNs, int Count)> Buckets { get; set; } = [];
    }
}
