using ClumsyCore;

namespace Clumsy.Dashboard;

/// <summary>
/// One vehicle as the dashboard shows it: what it reads of the vehicle at each update, and what the
/// page's buttons do to it. <see cref="MissionDashboard"/> makes one for a mission run; a program with
/// other vehicles (the VDA 5050 fleet) derives its own.
/// </summary>
/// <remarks>
/// <para><b>Threads.</b> <see cref="Capture"/>, <see cref="CaptureScene"/>, <see cref="SceneVersion"/>
/// and <see cref="DriveTasks"/> are called on the dashboard's update thread, one at a time, every
/// update interval: they must be quick and must not block (on a virtual clock's time provider that
/// thread takes part in the clock). <see cref="Execute"/> is called on a request thread, possibly
/// while an update runs, and may block briefly. None of them is ever called on the vehicle's own
/// control loop.</para>
/// <para>A derived class must act through the same path a program would (the queue's
/// <c>Pause</c>/<c>Resume</c>/<c>Stop</c>, the pilot's <c>DriveStop</c>, a VDA 5050 instant action), never by
/// writing drives itself.</para>
/// </remarks>
public abstract class DashboardVehicle
{
    /// <summary>Creates the vehicle's view.</summary>
    /// <param name="id">Its id on the page and in the control URLs: letters, digits, <c>-</c>, <c>_</c>, <c>.</c>; 1 – 64 characters.</param>
    /// <exception cref="ArgumentNullException"><paramref name="id"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="id"/> is empty, too long or has other characters.</exception>
    protected DashboardVehicle(string id)
    {
        ArgumentNullException.ThrowIfNull(id);
        if (id.Length is 0 or > 64 || !id.All(c => char.IsAsciiLetterOrDigit(c) || c is '-' or '_' or '.'))
        {
            throw new ArgumentException($"A vehicle id is 1 – 64 letters, digits, '-', '_' or '.'; '{id}' is not.", nameof(id));
        }

        Id = id;
    }

    /// <summary>The vehicle's id.</summary>
    public string Id { get; }

    /// <summary>
    /// Changes whenever <see cref="CaptureScene"/> would return something else (an obstacle appeared, a
    /// new order arrived); the dashboard captures the scene again only then. Default 0: never changes.
    /// </summary>
    public virtual long SceneVersion => 0;

    /// <summary>The DriveTasks whose tick statistics the page shows (ended ones included); default: none.</summary>
    public virtual IReadOnlyList<DriveTask> DriveTasks => [];

    /// <summary>Reads the vehicle now.</summary>
    /// <returns>Its state.</returns>
    public abstract VehicleFrame Capture();

    /// <summary>What changes seldom: the vehicle's footprint, the planned paths, the obstacles.</summary>
    /// <returns>The scene.</returns>
    public abstract VehicleScene CaptureScene();

    /// <summary>Carries out a button of the page.</summary>
    /// <param name="command">What to do.</param>
    /// <returns>Whether it was done, and what the page should say.</returns>
    public abstract DashboardCommandResult Execute(DashboardCommand command);
}
