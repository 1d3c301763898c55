using System.Net;
using System.Text.Json;
using Clumsy.Sim;
using ClumsyCore;

namespace Clumsy.Dashboard.Tests;

/// <summary>The server side: the JSON it sends, the stream, the control endpoints and their token.</summary>
public sealed class ServerTests
{
    [Fact]
    public async Task State_json_has_the_pose_the_drive_commands_and_the_rows()
    {
        await using DashboardServer server = await Support.StartAsync();
        server.Add(new RecordingVehicle("agv1"));
        server.UpdateNow();
        using HttpClient client = Support.Client(server);
        JsonElement state = await Support.GetJsonAsync(client, "api/state");

        Assert.True(state.GetProperty("seq").GetInt64() >= 1);
        Assert.False(state.GetProperty("requiresToken").GetBoolean());
        JsonElement v = Assert.Single(state.GetProperty("vehicles").EnumerateArray());
        Assert.Equal("agv1", v.GetProperty("id").GetString());
        Assert.Equal(1.5, v.GetProperty("t").GetDouble());
        Assert.Equal(1234.5, v.GetProperty("x").GetDouble());
        Assert.Equal(-50, v.GetProperty("y").GetDouble());
        Assert.Equal(0.25, v.GetProperty("heading").GetDouble());
        Assert.Equal(600, v.GetProperty("speed").GetDouble());
        Assert.Equal(650, v.GetProperty("commandedSpeed").GetDouble());
        Assert.Equal(0.01, v.GetProperty("steering").GetDouble());
        Assert.Equal(0.02, v.GetProperty("commandedSteering").GetDouble());
        Assert.Equal("running", v.GetProperty("state").GetString());
        Assert.Equal("row 0 'first', action 0 'drive' (line)", v.GetProperty("activity").GetString());
        JsonElement[] rows = [.. v.GetProperty("rows").EnumerateArray()];
        Assert.Equal(3, rows.Length);
        Assert.Equal("second", rows[1].GetProperty("name").GetString());
        Assert.Equal(["Waiting", "Waiting"], rows[1].GetProperty("actions").EnumerateArray().Select(a => a.GetString()));
        Assert.Equal("it broke", rows[2].GetProperty("error").GetString());
        JsonElement ticks = v.GetProperty("ticks");
        Assert.Equal(0, ticks.GetProperty("count").GetInt64());
        Assert.Equal(JsonValueKind.Array, v.GetProperty("stops").ValueKind);
    }

    [Fact]
    public async Task Scene_json_has_the_footprint_the_paths_the_obstacles_and_the_trail()
    {
        await using DashboardServer server = await Support.StartAsync();
        server.Add(new RecordingVehicle("agv1"));
        server.UpdateNow();
        using HttpClient client = Support.Client(server);
        JsonElement scene = await Support.GetJsonAsync(client, "api/scene");

        JsonElement v = Assert.Single(scene.GetProperty("vehicles").EnumerateArray());
        Assert.Equal(1100, v.GetProperty("wheelbase").GetDouble());
        Assert.Equal(700, v.GetProperty("width").GetDouble());
        JsonElement[] paths = [.. v.GetProperty("paths").EnumerateArray()];
        Assert.Equal("row 0.0", paths[0].GetProperty("label").GetString());
        Assert.Equal([0.0, 0, 5000, 0], paths[0].GetProperty("points").EnumerateArray().Select(p => p.GetDouble()));
        Assert.True(paths[1].GetProperty("points").GetArrayLength() > 10, "an arc is sampled along its length");
        JsonElement o = Assert.Single(v.GetProperty("obstacles").EnumerateArray());
        Assert.Equal("pallet", o.GetProperty("name").GetString());
        Assert.True(o.GetProperty("present").GetBoolean());
        Assert.Equal("from 4 s", o.GetProperty("times").GetString());
        Assert.Equal([1234.0, -50], v.GetProperty("trail").EnumerateArray().Select(p => p.GetDouble()));
    }

    [Fact]
    public async Task The_page_and_its_script_are_served_from_the_assembly()
    {
        await using DashboardServer server = await Support.StartAsync();
        using HttpClient client = Support.Client(server);
        using HttpResponseMessage page = await client.GetAsync("/");
        Assert.Equal(HttpStatusCode.OK, page.StatusCode);
        Assert.Equal("text/html", page.Content.Headers.ContentType?.MediaType);
        string html = await page.Content.ReadAsStringAsync();
        Assert.Contains("<canvas id=\"map\"", html, StringComparison.Ordinal);
        Assert.DoesNotContain("http", html.Replace("http-equiv", string.Empty, StringComparison.Ordinal), StringComparison.Ordinal); // nothing from elsewhere
        using HttpResponseMessage script = await client.GetAsync("/dashboard.js");
        Assert.Equal(HttpStatusCode.OK, script.StatusCode);
        Assert.Contains("EventSource", await script.Content.ReadAsStringAsync(), StringComparison.Ordinal);
        using HttpResponseMessage missing = await client.GetAsync("/nothing-here");
        Assert.Equal(HttpStatusCode.NotFound, missing.StatusCode);
    }

    /// <summary>
    /// The updates follow the time provider: on a virtual clock driven by this test, with a vehicle driving
    /// a line, the stream brings an update every 50 ms of virtual time (at least 10 a second), each with the pose then.
    /// </summary>
    [Fact]
    public async Task The_stream_brings_at_least_ten_updates_a_second_of_a_virtual_time_run()
    {
        // The clock is driven from one thread of its own that takes part in it (an async test hops threads):
        // while that thread blocks outside the clock, virtual time stands still, so nothing happens until it drives.
        VirtualClock clock = DriveClock.CreateVirtual();
        using var ready = new ManualResetEventSlim();
        using var go = new ManualResetEventSlim();
        using var finish = new ManualResetEventSlim();
        SimulatedVehicle? sim = null;
        long made = -1;
        Exception? failure = null;
        DashboardServer? server = null;
        var driver = new Thread(() =>
        {
            // Held until the finally has waited: a participant blocked outside the clock keeps virtual time
            // still while the test reads the stream (declared inside the try, it left the clock before the
            // finally, and the update timer ran virtual time ahead on its own).
            using IDisposable participation = clock.Participate("test driver");
            try
            {
                using var vehicle = new SimulatedVehicle("agv", clock, new SimulatedVehicleOptions { Seed = 1 });
                sim = vehicle;
                ready.Set();
                if (go.Wait(Support.Patience))
                {
                    long before = server!.Updates;
                    var movement = new SteeringLineFollowing { Pilot = vehicle, srcX = 0, srcY = 0, dstX = 20_000, dstY = 0, basespeed = 800 }.Follow();
                    DriveTask task = DriveTask.WaitDriveTaskBegin(movement, new DriveTaskOptions { Name = "drive" });
                    clock.Sleep(TimeSpan.FromSeconds(2)); // two seconds of virtual time, driving
                    made = server.Updates - before;
                    task.Stop();
                    Assert.Throws<DriveStoppedException>(() => task.Wait()); // stopped by the test, as planned
                }
            }
            catch (Exception ex)
            {
                failure = ex;
            }
            finally
            {
                ready.Set();
                finish.Wait(Support.Patience); // time stands still while the test reads and stops the server
            }
        })
        { IsBackground = true, Name = "test driver" };
        driver.Start();
        try
        {
            Assert.True(ready.Wait(Support.Patience));
            Assert.Null(failure);
            server = await Support.StartAsync(new DashboardOptions { TimeProvider = clock.AsTimeProvider() });
            server.Add(new RecordingVehicle("agv", sim));
            using HttpClient client = Support.Client(server);
            await using EventStream events = await EventStream.OpenAsync(client);
            using var cts = new CancellationTokenSource(Support.Patience);
            Assert.Equal("scene", (await events.NextAsync(cts.Token)).Name);
            Assert.Equal("state", (await events.NextAsync(cts.Token)).Name);
            Assert.True(await Support.EventuallyAsync(() => server.Subscribers == 1));
            go.Set();
            Assert.True(await Support.EventuallyAsync(() => Volatile.Read(ref made) >= 0 || failure is not null));
            Assert.Null(failure);

            var times = new List<double>();
            var xs = new List<double>();
            while (times.Count < made)
            {
                (string name, JsonElement data) = await events.NextAsync(cts.Token);
                if (name == "state")
                {
                    JsonElement v = data.GetProperty("vehicles")[0];
                    times.Add(v.GetProperty("t").GetDouble());
                    xs.Add(v.GetProperty("x").GetDouble());
                }
            }

            double span = times[^1] - times[0];
            Assert.True(span >= 1.5, $"the updates span {span} s of virtual time");
            Assert.True(times.Count / span >= 10, $"{times.Count} updates in {span} s of virtual time");
            Assert.True(xs[^1] > xs[0] + 500, $"the vehicle moved from x = {xs[0]} to {xs[^1]} mm");
        }
        finally
        {
            if (server is not null)
            {
                await server.DisposeAsync();
            }

            go.Set();
            finish.Set();
            Assert.True(driver.Join(Support.Patience), "the driver thread ended");
        }
    }

    [Fact]
    public async Task A_command_acts_on_the_vehicle_and_returns_its_result_which_the_next_update_shows()
    {
        await using DashboardServer server = await Support.StartAsync();
        var vehicle = new RecordingVehicle("agv1");
        server.Add(vehicle);
        using HttpClient client = Support.Client(server);

        (int status, JsonElement body) = await Support.PostAsync(client, "agv1", "pause");
        Assert.Equal(200, status);
        Assert.True(body.GetProperty("ok").GetBoolean());
        Assert.Equal("did Pause", body.GetProperty("message").GetString());
        Assert.Equal(200, (await Support.PostAsync(client, "agv1", "resume")).Status);
        Assert.Equal(200, (await Support.PostAsync(client, "agv1", "cancel")).Status);
        Assert.Equal(200, (await Support.PostAsync(client, "agv1", "estop")).Status);
        Assert.Equal([DashboardCommand.Pause, DashboardCommand.Resume, DashboardCommand.Cancel, DashboardCommand.EmergencyStop], vehicle.Commands);

        vehicle.Refuse = true;
        (status, body) = await Support.PostAsync(client, "agv1", "pause");
        Assert.Equal(409, status);
        Assert.False(body.GetProperty("ok").GetBoolean());

        server.UpdateNow();
        JsonElement last = (await Support.GetJsonAsync(client, "api/state")).GetProperty("vehicles")[0].GetProperty("lastCommand");
        Assert.Equal("pause", last.GetProperty("command").GetString());
        Assert.Equal("refused", last.GetProperty("message").GetString());

        Assert.Equal(404, (await Support.PostAsync(client, "nobody", "pause")).Status);
        Assert.Equal(404, (await Support.PostAsync(client, "agv1", "explode")).Status);
        Assert.Equal(5, vehicle.Commands.Count);
    }

    [Fact]
    public async Task With_a_token_required_a_command_without_it_is_refused_with_403_and_changes_nothing()
    {
        await using DashboardServer server = await Support.StartAsync(new DashboardOptions { RequireToken = true, Token = "s3cret-token" });
        var vehicle = new RecordingVehicle("agv1");
        server.Add(vehicle);
        using HttpClient client = Support.Client(server);

        Assert.True(server.RequiresToken);
        Assert.Equal("s3cret-token", server.Token);
        Assert.Contains("token=s3cret-token", server.PageAddress.ToString(), StringComparison.Ordinal);
        foreach (string command in new[] { "pause", "resume", "cancel", "estop" })
        {
            (int status, JsonElement body) = await Support.PostAsync(client, "agv1", command);
            Assert.Equal(403, status);
            Assert.False(body.GetProperty("ok").GetBoolean());
            Assert.Equal(403, (await Support.PostAsync(client, "agv1", command, token: "wrong-token")).Status);
            Assert.Equal(403, (await Support.PostAsync(client, "agv1", command, token: "s3cret-token-and-more")).Status);
        }

        Assert.Empty(vehicle.Commands);
        Assert.Equal(200, (await Support.PostAsync(client, "agv1", "pause", token: "s3cret-token")).Status);
        Assert.Equal([DashboardCommand.Pause], vehicle.Commands);

        // Reading needs no token.
        server.UpdateNow();
        Assert.True((await Support.GetJsonAsync(client, "api/state")).GetProperty("requiresToken").GetBoolean());
    }

    [Fact]
    public async Task Without_the_page_header_a_command_is_refused_even_on_loopback()
    {
        await using DashboardServer server = await Support.StartAsync();
        var vehicle = new RecordingVehicle("agv1");
        server.Add(vehicle);
        using HttpClient client = Support.Client(server);
        Assert.Equal(403, (await Support.PostAsync(client, "agv1", "estop", pageHeader: false)).Status);
        Assert.Empty(vehicle.Commands);
    }

    [Fact]
    public async Task Without_a_token_only_loopback_host_names_are_served()
    {
        await using DashboardServer server = await Support.StartAsync();
        var vehicle = new RecordingVehicle("agv1");
        server.Add(vehicle);
        using HttpClient client = Support.Client(server);
        using var request = new HttpRequestMessage(HttpMethod.Post, "api/vehicles/agv1/estop");
        request.Headers.Add("X-Clumsy-Request", "1");
        request.Headers.Host = "evil.example:5080"; // a name rebound to 127.0.0.1
        using HttpResponseMessage response = await client.SendAsync(request);
        Assert.Equal(HttpStatusCode.Forbidden, response.StatusCode);
        Assert.Empty(vehicle.Commands);
    }

    [Theory]
    [InlineData("http://127.0.0.1:5080/", true)]
    [InlineData("http://127.0.0.2:5080/", true)]
    [InlineData("http://localhost:5080/", true)]
    [InlineData("http://[::1]:5080/", true)]
    [InlineData("http://0.0.0.0:5080/", false)]
    [InlineData("http://[::]:5080/", false)]
    [InlineData("http://192.168.1.20:5080/", false)]
    public void A_token_is_forced_on_beyond_loopback(string url, bool loopback)
    {
        Assert.Equal(loopback, DashboardOptions.IsLoopback(new Uri(url)));
        Assert.Equal(!loopback, DashboardServer.TokenRequired(new DashboardOptions { Url = new Uri(url) }));
        Assert.True(DashboardServer.TokenRequired(new DashboardOptions { Url = new Uri(url), RequireToken = true }));
    }

    [Theory]
    [InlineData("https://127.0.0.1:5080/")]
    [InlineData("http://127.0.0.1:5080/dashboard")]
    [InlineData("http://some.host:5080/")]
    public async Task A_bad_url_is_refused(string url)
    {
        await Assert.ThrowsAsync<ArgumentException>(() => DashboardServer.StartAsync(new DashboardOptions { Url = new Uri(url) }));
    }

    [Fact]
    public async Task Bad_options_are_refused()
    {
        await Assert.ThrowsAsync<ArgumentOutOfRangeException>(() => DashboardServer.StartAsync(new DashboardOptions { UpdateInterval = TimeSpan.FromSeconds(5) }));
        await Assert.ThrowsAsync<ArgumentException>(() => DashboardServer.StartAsync(new DashboardOptions { Token = "short" }));
        Assert.Throws<ArgumentException>(() => new RecordingVehicle("has space"));
    }

    [Fact]
    public async Task The_same_vehicle_id_twice_is_refused()
    {
        await using DashboardServer server = await Support.StartAsync();
        server.Add(new RecordingVehicle("a"));
        Assert.Throws<ArgumentException>(() => server.Add(new RecordingVehicle("a")));
        Assert.True(server.Remove("a"));
        Assert.False(server.Remove("a"));
    }
}
