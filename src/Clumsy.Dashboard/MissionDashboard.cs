using Clumsy.Sim;
using Clumsy.Sim.Missions;
using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>
/// Shows a mission run on a <see cref="DashboardServer"/>: give it as <see cref="MissionRunOptions.Observer"/>.
/// When the rows are queued it adds the mission's vehicle to the page; on a virtual clock it paces
/// virtual time to wall-clock time (see <see cref="Pace"/>), so that a person (or a browser test) can
/// watch a run that would otherwise be over in a fraction of a second.
/// </summary>
/// <remarks>
/// <para><b>Pacing.</b> On a virtual clock a <see cref="VirtualTimePacer"/> holds the run to
/// <see cref="Pace"/> times the wall clock, in steps of <see cref="PaceStep"/>; the run stays
/// deterministic (its control ticks, physics and <c>run.jsonl</c> do not depend on the real sleeps).
/// On a real-time clock nothing is paced.</para>
/// <para><b>Threads.</b> <see cref="MissionObserver.Started"/> and <see cref="MissionObserver.Ended"/>
/// come on the runner's thread; the other members may be used from any thread.</para>
/// </remarks>
public sealed class MissionDashboard : MissionObserver
{
    private readonly DashboardServer _server;
    private readonly TaskCompletionSource<MissionRunView> _started = new(TaskCreationOptions.RunContinuationsAsynchronously);
    private readonly TaskCompletionSource _ended = new(TaskCreationOptions.RunContinuationsAsynchronously);
    private MissionDashboardVehicle? _vehicle;
    private VirtualTimePacer? _pacer;

    /// <summary>Creates the observer.</summary>
    /// <param name="server">The dashboard to show the run on.</param>
    /// <param name="pace">On a virtual clock: how many times as fast as the wall clock the run may go (1: real time); null: not paced (as fast as possible). Greater than 0, at most 1000.</param>
    /// <exception cref="ArgumentNullException"><paramref name="server"/> is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="pace"/> is out of range.</exception>
    public MissionDashboard(DashboardServer server, double? pace = 1.0)
    {
        ArgumentNullException.ThrowIfNull(server);
        if (pace is double p && !(p > 0 && p <= 1000))
        {
            throw new ArgumentOutOfRangeException(nameof(pace), pace, "The pace must be greater than 0 and at most 1000.");
        }

        _server = server;
        Pace = pace;
    }

    /// <summary>The step of virtual time between two checks of the pacer: 10 ms (<see cref="VirtualTimePacer.DefaultStep"/>).</summary>
    public static TimeSpan PaceStep => VirtualTimePacer.DefaultStep;

    /// <summary>How many times as fast as the wall clock a virtual-time run goes; null: not paced.</summary>
    public double? Pace { get; }

    /// <summary>Completes when the run has started (its vehicle is on the page) with the run's view.</summary>
    public Task<MissionRunView> RunStarted => _started.Task;

    /// <summary>Completes when the run is over.</summary>
    public Task RunEnded => _ended.Task;

    /// <inheritdoc/>
    public override void Started(MissionRunView run)
    {
        ArgumentNullException.ThrowIfNull(run);
        _vehicle = new MissionDashboardVehicle(run);
        _server.Add(_vehicle);
        DriveClock clock = run.Vehicle.Clock;
        if (clock.IsVirtual && Pace is double pace)
        {
            _pacer = VirtualTimePacer.Start(clock, pace, PaceStep);
        }

        _started.TrySetResult(run);
    }

    /// <inheritdoc/>
    public override void Ended(MissionRunView run)
    {
        ArgumentNullException.ThrowIfNull(run);
        _pacer?.Dispose(); // the pacer leaves the clock at its next step (at once, once it is the only participant)
        _vehicle?.MarkEnded();
        _ended.TrySetResult();
    }
}
