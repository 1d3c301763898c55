using System.Diagnostics;
using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Runs a mission on a simulated vehicle — what <c>dotnet run --project src/Clumsy.Cli</c> (the <c>clumsy</c> tool) does:
/// reads and checks the mission file, builds the world (vehicle, obstacles with their times), queues
/// its rows on a <see cref="SimpleAgvInterface"/>, shows progress while they run, then prints a summary
/// (rows, tick statistics) and writes <c>trajectory.png</c>, <c>timing.png</c> and <c>run.jsonl</c>.
/// </summary>
/// <remarks>
/// <para><b>Before anything moves.</b> The whole mission is parsed and checked and every movement
/// and condition constructed (so their own parameter checks run) before the first DriveTask starts
/// and before the output folder is touched; a bad mission throws <see cref="MissionException"/>. Then
/// the output folder is created and a probe file written in it and deleted, so that a folder the
/// files cannot be written to is refused (<see cref="IOException"/>) still before anything moves.</para>
/// <para><b>Time.</b> In real time the mission takes as long as it takes; in virtual time
/// (<see cref="MissionRunOptions.VirtualTime"/>) it runs as fast as the CPU allows, and the same seed
/// gives the same <c>run.jsonl</c> byte for byte. The calling thread takes part in the virtual clock
/// for the length of <see cref="Run()"/>.</para>
/// <para><b>Threads.</b> One run per instance, on the calling thread; instances are independent (each
/// has its own clock and vehicle) and may run in parallel. Nothing ambient is changed:
/// <see cref="PilotBase.Default"/> is left alone.</para>
/// </remarks>
public sealed class MissionRunner
{
    /// <summary>How long the vehicle is left to come to rest after the last row, before the end pose is taken.</summary>
    private static readonly TimeSpan s_settle = TimeSpan.FromMilliseconds(300);

    /// <summary>How long the end of a run waits at most for the vehicle to come to rest.</summary>
    private static readonly TimeSpan s_restLimit = TimeSpan.FromSeconds(10);

    /// <summary>What to run.</summary>
    private readonly MissionRunOptions _options;

    /// <summary>Where progress and the summary go.</summary>
    private readonly TextWriter _output;

    /// <summary>The executor of the run, once it exists.</summary>
    private MissionExecutor? _executor;

    /// <summary>What <see cref="MissionRunOptions.Observer"/> was given, once the rows are queued.</summary>
    private MissionRunView? _view;

    /// <summary>Creates a runner.</summary>
    /// <param name="options">What to run and how.</param>
    /// <param name="output">Where progress and the summary go.</param>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    public MissionRunner(MissionRunOptions options, TextWriter output)
    {
        ArgumentNullException.ThrowIfNull(options);
        ArgumentNullException.ThrowIfNull(output);
        _options = options;
        _output = output;
    }

    /// <summary>How many DriveTasks this runner has started (0 when the mission was refused).</summary>
    public int DriveTasksStarted => _executor?.Tasks.Count ?? 0;

    /// <summary>Runs a mission: see <see cref="Run()"/>.</summary>
    /// <param name="options">What to run and how.</param>
    /// <param name="output">Where progress and the summary go.</param>
    /// <returns>The outcome.</returns>
    /// <exception cref="MissionException">The mission file was refused; nothing moved and nothing was written.</exception>
    /// <exception cref="IOException">The output folder could not be created or written (before anything moved).</exception>
    /// <exception cref="UnauthorizedAccessException">The output folder may not be created (before anything moved).</exception>
    public static MissionResult Run(MissionRunOptions options, TextWriter output) => new MissionRunner(options, output).Run();

    /// <summary>Reads, checks and runs the mission, prints the summary and writes the output files.</summary>
    /// <returns>The outcome; <see cref="MissionResult.ExitCode"/> is 0 only when every row is Done.</returns>
    /// <exception cref="MissionException">The mission file was refused; nothing moved and nothing was written.</exception>
    /// <exception cref="IOException">The output folder could not be created or written (before anything moved).</exception>
    /// <exception cref="UnauthorizedAccessException">The output folder may not be created (before anything moved).</exception>
    /// <exception cref="InvalidOperationException">The runner has already run.</exception>
    public MissionResult Run()
    {
        if (_executor is not null)
        {
            throw new InvalidOperationException("A MissionRunner runs once; make a new one.");
        }

        Mission mission = _options.MissionPath is null ? MissionLoader.LoadDefault() : MissionLoader.LoadFile(_options.MissionPath);
        if (_options.Seed is int seed)
        {
            mission = mission with { Vehicle = mission.Vehicle with { Seed = seed } };
        }

        DriveClock clock = _options.VirtualTime ? DriveClock.CreateVirtual() : DriveClock.RealTime;
        var wall = Stopwatch.StartNew();
        RunOutcome outcome;
        using (clock.Participate("mission runner"))
        {
            using var vehicle = new SimulatedVehicle("agv", clock, mission.Vehicle);
            var recorder = new RunRecorder(vehicle, clock.Timestamp);
            _executor = new MissionExecutor(mission, vehicle, recorder);
            _executor.Validate();
            PrepareOutputFolder(_options.OutputDirectory);
            WriteHeader(mission);
            try
            {
                outcome = RunQueue(mission, vehicle, recorder, _executor);
            }
            finally
            {
                // The observer (a dashboard) hears of the end while the vehicle is still there to read.
                if (_view is not null)
                {
                    _options.Observer?.Ended(_view);
                }
            }
        }

        wall.Stop();
        IReadOnlyList<DriveTask> tasks = _executor.Tasks;
        TickSummary ticks = TickStatistics.Merge(tasks);
        TaskTicks[] perTask = [.. tasks.Select(t => new TaskTicks(t.Name, t.Statistics))];
        var files = new List<string>();
        double[] crossTrack = new PlannedPath(mission).CrossTracks(outcome.Recorder.Ticks);
        List<string> problems = WriteFiles(mission, outcome, ticks, crossTrack, files);
        int exit = outcome.Interrupted ? 130 : outcome.Rows.All(r => r.State == QueueItemState.Done) && problems.Count == 0 ? 0 : 1;
        var result = new MissionResult(
            exit,
            mission.Name,
            outcome.Rows,
            ticks,
            perTask,
            outcome.MissionTime,
            outcome.EndPose,
            outcome.Interrupted || outcome.TimedOut,
            files);
        int worst = crossTrack.Length == 0 ? -1 : Array.IndexOf(crossTrack, crossTrack.MaxBy(Math.Abs));
        TickSample? worstTick = worst < 0 ? null : outcome.Recorder.Ticks[worst];
        var facts = new SummaryFacts(wall.Elapsed, outcome.Recorder.TickCount, outcome.Odometer, outcome.Collided, outcome.MinClearance, outcome.StopReason, problems)
        {
            MaxCrossTrack = worst < 0 ? 0 : Math.Abs(crossTrack[worst]),
            MaxCrossTrackAt = worstTick,
        };
        MissionSummary.Write(_output, mission, _options, result, facts);
        return result;
    }

    /// <summary>
    /// Creates the output folder and proves that files can be written in it by writing and deleting a
    /// probe file, so that a folder that exists but is read-only is refused now rather than when the
    /// mission has driven.
    /// </summary>
    /// <exception cref="IOException">The folder cannot be created, or no file can be written in it.</exception>
    /// <exception cref="UnauthorizedAccessException">The folder may not be created.</exception>
    private static void PrepareOutputFolder(string folder)
    {
        Directory.CreateDirectory(folder);
        string probe = Path.Combine(folder, string.Create(CultureInfo.InvariantCulture, $".clumsy-write-probe-{Environment.ProcessId}-{Guid.NewGuid():N}"));
        try
        {
            using (var stream = new FileStream(probe, FileMode.CreateNew, FileAccess.Write, FileShare.None, bufferSize: 1, FileOptions.DeleteOnClose))
            {
                stream.WriteByte(0);
                stream.Flush(flushToDisk: true);
            }
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
        {
            throw new IOException($"no file can be written in it ({ex.Message.TrimEnd('.')})", ex);
        }
    }

    private void WriteHeader(Mission mission)
    {
        string time = _options.VirtualTime ? "virtual time (as fast as possible)" : "real time";
        _output.WriteLine(string.Create(
            CultureInfo.InvariantCulture,
            $"Mission '{mission.Name}' from {mission.Source}: {Count(mission.Rows.Count, "row")}, {Count(mission.Obstacles.Count, "obstacle")}; {time}, seed {mission.Vehicle.Seed}; output to {_options.OutputDirectory}"));
        if (mission.Description is { } description)
        {
            _output.WriteLine("  " + description);
        }

        _output.Flush();
    }

    private static string Count(int n, string what) => string.Create(CultureInfo.InvariantCulture, $"{n} {what}{(n == 1 ? string.Empty : "s")}");

    /// <summary>Queues the rows, waits for them (or the time limit, or Ctrl-C), lets the vehicle come to rest.</summary>
    private RunOutcome RunQueue(Mission mission, SimulatedVehicle vehicle, RunRecorder recorder, MissionExecutor executor)
    {
        DriveClock clock = vehicle.Clock;
        long t0 = recorder.StartTimestamp;
        ClockSignal allEnded = clock.CreateSignal();
        int lastRow = mission.Rows.Count - 1;
        bool interrupted = false;
        bool timedOut = false;
        string? stopReason = null;
        IReadOnlyList<QueueRowInfo> info;
        using (var queue = new SimpleAgvInterface(vehicle))
        using (var progress = new ProgressReporter(_output, _options.Progress, vehicle, executor, t0, mission.Rows.Count, _options.TerminalWidth))
        {
            queue.Changed += progress.OnQueueChanged;
            queue.Changed += (_, e) =>
            {
                bool rowEnded = e.ActionIndex < 0 && e.State is QueueItemState.Done or QueueItemState.Failed or QueueItemState.Skipped;
                if (rowEnded && (e.Row.Index == lastRow || e.Row.SafetyStop is not null))
                {
                    allEnded.Set(); // the last row ended, or a safety stop halted the queue
                }
            };

            using (var obstacles = new ObstacleScheduler(vehicle, mission.Obstacles, t0, progress.Line))
            {
                foreach (RowSpec row in mission.Rows)
                {
                    queue.Queue(row.Name, executor.BuildRow(row));
                }

                if (_options.Observer is { } observer)
                {
                    _view = new MissionRunView(mission, vehicle, queue, executor, t0);
                    observer.Started(_view);
                }

                // Registered after the rows are queued: a stop skips every row not run yet (rows queued after a stop would run).
                using (_options.Cancellation.Register(() =>
                {
                    interrupted = true;
                    stopReason = "interrupted (Ctrl-C)";
                    progress.Line(clock.Timestamp - t0, "interrupted: stopping the queue (drives zeroed)");
                    queue.Stop(stopReason);
                }))
                {
                    long deadline = t0 + DriveClock.ToNanoseconds(TimeSpan.FromMilliseconds(mission.TimeLimitMs));
                    if (!clock.WaitUntil(deadline, allEnded))
                    {
                        timedOut = true;
                        stopReason = string.Create(CultureInfo.InvariantCulture, $"the mission's time limit of {mission.TimeLimitMs / 1000:0.#} s was reached");
                        progress.Line(clock.Timestamp - t0, stopReason + ": stopping the queue (drives zeroed)");
                        queue.Stop(stopReason);
                    }

                    queue.WaitIdle();
                    if (queue.HaltedBy is { SafetyStop: { } why } halted)
                    {
                        // The vehicle does not move on by itself after a safety stop: the mission ends here.
                        stopReason = $"the queue halted after a safety stop ({why}) in row {halted.Index} '{halted.Name}'";
                        progress.Line(clock.Timestamp - t0, stopReason + ": the rows after it are not run");
                        queue.Stop(stopReason);
                    }
                }

                executor.Finished();
                if (!interrupted)
                {
                    // The summary's end pose, odometer and closest approach are those of a vehicle at rest:
                    // one still braking from a stop (an obstacle, a failed row) is waited for, within bounds.
                    long restBy = clock.Timestamp + DriveClock.ToNanoseconds(s_restLimit);
                    clock.Sleep(s_settle);
                    while (vehicle.ActualSpeed != 0 && clock.Timestamp < restBy)
                    {
                        clock.Sleep(s_settle);
                    }
                }
            }

            info = queue.queueInfo;
        }

        RowResult[] rows =
        [
            .. info.Select(r => new RowResult(
                r.Index,
                r.Name,
                r.State,
                r.Duration,
                r.stopped_reason,
                r.exception,
                r.ActionStates,
                [.. Enumerable.Range(0, r.Actions.Count).SelectMany(a => executor.NotesOf(r.Index, a).Select(n => $"action {a}: {n}"))])),
        ];
        return new RunOutcome(
            rows,
            DriveClock.ToTimeSpan(clock.Timestamp - t0),
            vehicle.TruePose,
            vehicle.Odometer,
            vehicle.Collided,
            vehicle.MinObstacleClearance,
            interrupted,
            timedOut,
            stopReason,
            recorder);
    }

    /// <summary>Writes run.jsonl, trajectory.png and timing.png; returns the problems (a file that could not be written).</summary>
    private List<string> WriteFiles(Mission mission, RunOutcome outcome, TickSummary ticks, double[] crossTrack, List<string> files)
    {
        var problems = new List<string>();
        IReadOnlyList<TickSample> samples = outcome.Recorder.Ticks;
        IReadOnlyList<StopMarker> stops = outcome.Recorder.Stops;
        Write("run.jsonl", path => RunLog.Write(path, samples, crossTrack));
        Write("trajectory.png", path => MissionPlots.Trajectory(path, mission, samples, stops, outcome.EndPose, crossTrack));
        Write("timing.png", path => MissionPlots.Timing(path, mission, ticks, _options.VirtualTime));
        return problems;

        void Write(string name, Action<string> write)
        {
            string path = Path.Combine(_options.OutputDirectory, name);
            try
            {
                write(path);
                files.Add(path);
            }
#pragma warning disable CA1031 // One file that cannot be written (a missing native plotting library, a full disk) must not lose the others or the summary.
            catch (Exception ex)
#pragma warning restore CA1031
            {
                problems.Add($"{path} could not be written: {ex.GetType().Name}: {ex.Message}");
            }
        }
    }

    /// <summary>What the queue run produced.</summary>
    private sealed record RunOutcome(
        IReadOnlyList<RowResult> Rows,
        TimeSpan MissionTime,
        Pose EndPose,
        double Odometer,
        bool Collided,
        double MinClearance,
        bool Interrupted,
        bool TimedOut,
        string? StopReason,
        RunRecorder Recorder);
}
